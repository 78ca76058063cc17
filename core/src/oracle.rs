//! The oracle: second-order duals over all element coordinates on the total energy.
//!
//! Slow and obviously correct; the reference every fast path is tested against.

use crate::element::{AncfElement, Element, EnergyModel};
use crate::interpolation::Interpolation;
use crate::scalar::Scalar;
use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, DimName, Vector3, U1};
use num_dual::{Derivative, Dual2Vec};

/// Energy, gradient and Hessian (row-major) of an element's total energy by second-order
/// forward AD over all `3 · N_SHAPE` coordinates.
///
/// Runs on a thread with a large stack: a dual number over 48 coordinates carries a
/// 48 × 48 Hessian, and the generic energy code keeps a few dozen of them alive.
pub fn oracle<I, M>(el: &AncfElement<I, M>, q: &[f64]) -> (f64, Vec<f64>, Vec<f64>)
where
    I: Interpolation,
    M: EnergyModel<I>,
    Dual2Vec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
{
    let ndof = I::Dofs::dim();
    assert_eq!(q.len(), ndof, "oracle: coordinate vector has the wrong length");
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .stack_size(1 << 29)
            .spawn_scoped(s, || {
                let x: Vec<Dual2Vec<f64, I::Dofs>> = (0..ndof)
                    .map(|i| {
                        Dual2Vec::new(
                            q[i],
                            Derivative::derivative_generic(U1, I::Dofs::name(), i),
                            Derivative::none(),
                        )
                    })
                    .collect();
                let qv: Vec<Vector3<Dual2Vec<f64, I::Dofs>>> = x
                    .chunks_exact(3)
                    .map(|c| Vector3::new(c[0], c[1], c[2]))
                    .collect();
                let w = el.model().energy_generic(&qv);
                let g = w.v1.unwrap_generic(U1, I::Dofs::name());
                let h = w.v2.unwrap_generic(I::Dofs::name(), I::Dofs::name());
                let grad: Vec<f64> = (0..ndof).map(|i| g[i]).collect();
                let mut hess = vec![0.0; ndof * ndof];
                for i in 0..ndof {
                    for j in 0..ndof {
                        hess[i * ndof + j] = h[(i, j)];
                    }
                }
                (w.re, grad, hess)
            })
            .expect("spawn oracle thread")
            .join()
            .expect("oracle thread panicked")
    })
}

/// Energy, gradient and Hessian (row-major) of any element that offers
/// [`Element::oracle_directional`], entry by entry: `Q_i` and `K_ij` from the hyper-dual
/// energy along the unit directions `e_i`, `e_j` (`n (n + 1) / 2` evaluations). The same
/// AD over all coordinates as [`oracle`], reachable through `dyn Element` (the property
/// harness over the variant registry uses it); `None` if the element has no oracle.
pub fn oracle_dense(el: &dyn Element, q: &[f64]) -> Option<(f64, Vec<f64>, Vec<f64>)> {
    let n = q.len();
    let mut grad = vec![0.0; n];
    let mut hess = vec![0.0; n * n];
    let mut energy = 0.0;
    let (mut ei, mut ej) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        ei[i] = 1.0;
        for j in i..n {
            ej[j] = 1.0;
            let d = el.oracle_directional(q, &ei, &ej)?;
            if i == 0 && j == 0 {
                energy = d.energy;
            }
            if j == i {
                grad[i] = d.along_v;
            }
            hess[i * n + j] = d.mixed;
            hess[j * n + i] = d.mixed;
            ej[j] = 0.0;
        }
        ei[i] = 0.0;
    }
    Some((energy, grad, hess))
}
