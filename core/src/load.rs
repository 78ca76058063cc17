//! Configuration-dependent loads: generalized forces that change with the deformation.
//!
//! A dead force on a position is a constant vector; a moment at large rotation is not: its
//! generalized forces on the slope vectors of a node depend on the current slopes (a dead
//! moment keeps its axis in space while the fibres it turns rotate, a follower moment turns
//! with them), see [`crate::moments`]. Such a load is a function `f(x)` of the few global
//! coordinates `x` it acts on; the residual of the model is
//! `r(u, λ) = Q_int(q) − λ (F_ext + f(x)) − F_dead` and its tangent gains the load stiffness
//! `−λ ∂f/∂x`, which is non-symmetric for a load without a potential (a follower moment, a
//! dead moment in three dimensions). The Jacobian is computed by forward-mode AD
//! ([`forward_jacobian`]) over the load's own code, written once over dual numbers.

use num_dual::Dual64;

/// A load whose generalized forces depend on the configuration (see the module docs).
///
/// `x` holds the load's coordinates in the order the load was added with
/// ([`crate::model::ModelBuilder::add_configuration_load`]): three per nodal vector.
pub trait ConfigurationLoad: Send + Sync {
    /// What the load is, for error messages.
    fn describe(&self) -> String;
    /// Number of coordinates `x` the load acts on (three per nodal vector).
    fn n_coordinates(&self) -> usize;
    /// The generalized forces `f(x)` at load factor 1 (overwrites `f`).
    fn force(&self, x: &[f64], f: &mut [f64]) -> Result<(), String>;
    /// `f(x)` and its exact Jacobian `J = ∂f/∂x`, row-major (`J[a·n + b] = ∂f_a/∂x_b`).
    fn force_and_jacobian(&self, x: &[f64], f: &mut [f64], j: &mut [f64]) -> Result<(), String>;
    /// Whether `J` is symmetric at every `x` (the load has a potential).
    fn is_conservative(&self) -> bool;
}

/// `f(x)` and `J = ∂f/∂x` of a vector function written over any [`crate::scalar::Scalar`], by forward-mode
/// AD: one evaluation over first-order dual numbers per input direction (loads act on a
/// few nodal vectors, so `n` is small). `eval(x, f)` overwrites `f`.
pub fn forward_jacobian<F>(x: &[f64], f: &mut [f64], j: &mut [f64], eval: F) -> Result<(), String>
where
    F: Fn(&[Dual64], &mut [Dual64]) -> Result<(), String>,
{
    let n = x.len();
    let m = f.len();
    debug_assert_eq!(j.len(), m * n);
    let mut xd: Vec<Dual64> = x.iter().map(|&v| Dual64::from(v)).collect();
    let mut fd = vec![Dual64::from(0.0); m];
    for b in 0..n {
        xd[b].eps = 1.0;
        eval(&xd, &mut fd)?;
        xd[b].eps = 0.0;
        for a in 0..m {
            j[a * n + b] = fd[a].eps;
        }
    }
    if n == 0 {
        eval(&xd, &mut fd)?;
    }
    for (fa, d) in f.iter_mut().zip(&fd) {
        *fa = d.re;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::DualNum;

    #[test]
    fn forward_jacobian_of_a_nonsymmetric_map() {
        // f(x) = (x0 x1, sin x0 + x1²): J = [[x1, x0], [cos x0, 2 x1]].
        let eval = |x: &[Dual64], f: &mut [Dual64]| {
            f[0] = x[0] * x[1];
            f[1] = x[0].sin() + x[1] * x[1];
            Ok(())
        };
        let (mut f, mut j) = ([0.0; 2], [0.0; 4]);
        forward_jacobian(&[0.3, -1.2], &mut f, &mut j, eval).unwrap();
        assert!((f[0] + 0.36).abs() < 1e-15);
        let expect = [-1.2, 0.3, 0.3f64.cos(), -2.4];
        for (a, b) in j.iter().zip(expect) {
            assert!((a - b).abs() < 1e-15, "{j:?}");
        }
    }
}
