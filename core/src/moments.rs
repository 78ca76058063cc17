//! Concentrated moments as generalized forces on the slope vectors of a node.
//!
//! An ANCF node has no rotation coordinates: a moment `M` does its work through the slope
//! vectors `a_k` of the node (`r_x`, `r_y`, `r_z`, whichever the node carries). Under an
//! infinitesimal rotation `δθ` of the node's material fibres `δa_k = δθ × a_k`, so
//! generalized forces `f_k` on the slopes do the work of `M` when
//! `Σ_k f_k · (δθ × a_k) = δθ · Σ_k a_k × f_k = M · δθ` for every `δθ`, i.e.
//! `A f = M` with `A = [S(a_1) … S(a_n)]`, `S(a) b = a × b`. Of the many solutions the
//! minimum-norm one `f = Aᵀ (A Aᵀ)⁻¹ M` spreads the moment over the slopes evenly: on an
//! orthonormal thin-plate node (`r_x = e₁`, `r_y = e₂`) a bending moment `M₂ e₂` becomes
//! `f_x = −M₂ e₃`, the couple of a force pair across the fibre `r_x`, and a drilling
//! moment about `e₃` is shared by both slopes. A node with a single slope (the director
//! `r_z` of a shell) cannot take the component of `M` along it (a drilling moment), which
//! is refused.
//!
//! The forces are evaluated at the reference slopes and stay fixed: the moment is exact
//! to first order in the rotation (small-rotation moments); large-rotation dead and
//! follower moments need configuration-dependent load potentials.

use nalgebra::{Matrix3, Vector3};

/// The skew matrix `S(a)` of `b ↦ a × b`.
fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a[2], a[1], a[2], 0.0, -a[0], -a[1], a[0], 0.0)
}

/// The minimum-norm generalized forces on the slope vectors `slopes` of a node that do the
/// work of the moment `moment` under infinitesimal rotations (see the module docs), in the
/// order of `slopes`.
///
/// # Errors
/// No slopes, a zero slope, or a component of the moment that the slopes cannot take (the
/// drilling moment about a single director).
pub fn moment_on_slopes(moment: Vector3<f64>, slopes: &[Vector3<f64>]) -> Result<Vec<Vector3<f64>>, String> {
    if !moment.iter().all(|m| m.is_finite()) {
        return Err(format!("the moment {:?} is not finite", moment.as_slice()));
    }
    if slopes.is_empty() {
        return Err("the node has no slope vectors for a moment to act on (positions only)".into());
    }
    if slopes.iter().any(|a| a.norm() == 0.0 || !a.norm().is_finite()) {
        return Err("a slope vector of the node is zero".into());
    }
    // A Aᵀ = Σ S(a) S(a)ᵀ = Σ (|a|² I − a aᵀ).
    let aat: Matrix3<f64> = slopes
        .iter()
        .map(|a| skew(a) * skew(a).transpose())
        .fold(Matrix3::zeros(), |m, x| m + x);
    let v = if slopes.len() == 1 {
        // Rank two: no work along the director itself.
        let a = slopes[0];
        let n = a / a.norm();
        let drilling = moment.dot(&n);
        if drilling.abs() > 1e-12 * moment.norm() {
            return Err(format!(
                "the moment has a component {drilling:e} about the node's only slope vector (a drilling \
                 moment), which the element's kinematics cannot take"
            ));
        }
        (moment - n * drilling) / a.norm_squared()
    } else {
        let inv = aat
            .try_inverse()
            .ok_or("the slope vectors of the node are parallel: they cannot take a moment")?;
        inv * moment
    };
    // f_k = S(a_k)ᵀ v = v × a_k.
    Ok(slopes.iter().map(|a| v.cross(a)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forces_do_the_work_of_the_moment_for_any_rotation() {
        let slopes = [
            Vector3::new(1.0, 0.1, 0.0),
            Vector3::new(-0.2, 0.9, 0.1),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        let m = Vector3::new(0.3, -1.2, 0.7);
        for n in 2..=3 {
            let f = moment_on_slopes(m, &slopes[..n]).unwrap();
            for dtheta in [Vector3::x(), Vector3::y(), Vector3::z()] {
                let work: f64 = slopes[..n]
                    .iter()
                    .zip(&f)
                    .map(|(a, fk)| fk.dot(&dtheta.cross(a)))
                    .sum();
                assert!(
                    (work - m.dot(&dtheta)).abs() < 1e-14,
                    "{n}: {work} vs {}",
                    m.dot(&dtheta)
                );
            }
        }
    }

    #[test]
    fn a_director_takes_no_drilling_moment() {
        let d = [Vector3::new(0.0, 0.0, 1.0)];
        let f = moment_on_slopes(Vector3::new(0.0, 2.0, 0.0), &d).unwrap();
        assert!((f[0] - Vector3::new(2.0, 0.0, 0.0)).norm() < 1e-15);
        assert!(moment_on_slopes(Vector3::new(0.0, 0.0, 1.0), &d)
            .unwrap_err()
            .contains("drilling"));
    }
}
