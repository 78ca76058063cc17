//! A new element in three declarations: an interpolation, a density and a term.
//!
//! Every element of this crate is built the same way, and so is a user's own:
//!
//! 1. **The interpolation**, declared by its Ciarlet triple with
//!    [`ancf_derive::interpolation!`]: the polynomial space (`monomials`), the reference
//!    nodes and the nodal functionals (`dofs`: `r`, `r_x`, `r_z`, …). The macro derives
//!    the shape functions by inverting the functionals' matrix in exact arithmetic (thesis
//!    Section 5, the shape functions `N = C m` of eq. 5.5).
//! 2. **The energy density** `ψ`, a [`Density`](ancf_core::density::Density) written
//!    once over any scalar as a function of a few *invariants* of the kinematic vectors
//!    `g_c` (partial derivatives of the position field at the point): here the metric
//!    `r_x·r_x, r_y·r_y, r_x·r_y` of a membrane, with the Green–Lagrange membrane strain
//!    `E_αβ = ½ (r_α·r_β − R_α·R_β)` of thesis eq. 6.20 and the energy
//!    `ψ = k/2 (E₁₁² + E₂₂² + 2 E₁₂²)`. Nothing is differentiated by hand: the fast path
//!    differentiates `ψ` over its invariants ([`ancf_core::invariant`]), the oracle over
//!    all element coordinates.
//! 3. **The term** ([`Term`](ancf_core::term::Term)): the density integrated with a
//!    quadrature rule over the element; a tuple, `Vec`, `Option` or
//!    [`Either`](ancf_core::compose::Either) of terms is an energy model too
//!    ([`ancf_core::compose`]).
//!
//! The element is then held to the checks every element of the crate passes (the property
//! harness of the test crate runs the same ones over all registered variants): the
//! reference configuration is strain free, a rigid motion stores no energy, and the fast
//! path's forces and tangent equal the oracle's ([`ancf_core::oracle::oracle`]: second-order
//! duals over all coordinates on the same energy).
//!
//! ```rust
//! use ancf_core::density::{Density, KinematicVector, Prepared};
//! use ancf_core::element::{AncfElement, Element};
//! use ancf_core::invariant::{Invariants, Primitive};
//! use ancf_core::nalgebra::{Rotation3, Vector3};
//! use ancf_core::oracle::oracle;
//! use ancf_core::quadrature::{gauss_legendre, CellRule};
//! use ancf_core::scalar::Scalar;
//! use ancf_core::term::Term;
//!
//! ancf_derive::interpolation! {
//!     /// Bilinear 4-node membrane: position only, nodal `r` (12 dof).
//!     pub struct Membrane4 {
//!         monomials: [1, x, y, x*y],
//!         nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
//!         dofs: [r],
//!         name: "membrane4",
//!     }
//! }
//!
//! /// Saint Venant–Kirchhoff membrane with an isotropic, contraction-free stiffness `k`:
//! /// `ψ = k/2 (E₁₁² + E₂₂² + 2 E₁₂²)` per unit reference area (thesis eq. 6.18, 6.20).
//! #[derive(Clone, Debug)]
//! struct Membrane {
//!     stiffness: f64,
//! }
//!
//! impl Density<3> for Membrane {
//!     /// The reference metric `R_α·R_β` at the point.
//!     type Point = [f64; 3];
//!
//!     fn name(&self) -> &'static str {
//!         "membrane"
//!     }
//!
//!     /// `g₀ = r_x`, `g₁ = r_y` at the integration point.
//!     fn kinematics(&self) -> Vec<KinematicVector> {
//!         vec![KinematicVector::at_point([1, 0, 0]), KinematicVector::at_point([0, 1, 0])]
//!     }
//!
//!     fn prepare(&self, _xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<[f64; 3]>, String> {
//!         Ok(Prepared {
//!             point: [g0[0].dot(&g0[0]), g0[1].dot(&g0[1]), g0[0].dot(&g0[1])],
//!             invariants: Invariants::simple(&[
//!                 Primitive::Dot(0, 0),
//!                 Primitive::Dot(1, 1),
//!                 Primitive::Dot(0, 1),
//!             ]),
//!         })
//!     }
//!
//!     /// Quadratic in the metric: expanded exactly once per point (checked when the
//!     /// term is built).
//!     fn quadratic(&self) -> bool {
//!         true
//!     }
//!
//!     fn density<D: Scalar>(&self, metric: &[D; 3], reference: &[f64; 3]) -> D {
//!         let e = |k: usize| (metric[k] - D::from(reference[k])) * D::from(0.5);
//!         let (e11, e22, e12) = (e(0), e(1), e(2));
//!         (e11 * e11 + e22 * e22 + e12 * e12 * D::from(2.0)) * D::from(0.5 * self.stiffness)
//!     }
//! }
//!
//! fn main() {
//!     // A 2 × 1 rectangle: the nodes of Membrane4 are its corners.
//!     let half = [1.0, 0.5, 0.005];
//!     let q0 = vec![0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 1.0, 0.0];
//!     let g2 = gauss_legendre(2);
//!     let term = Term::<Membrane4, _, 3>::new(
//!         Membrane { stiffness: 1.0e3 },
//!         CellRule::surface(&g2, &g2),
//!         half,
//!         &q0,
//!     )
//!     .expect("a valid term");
//!     let el = AncfElement::<Membrane4, _>::new("membrane4 gauss2", term, half, q0.clone());
//!     let n = el.n_dof();
//!     let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
//!
//!     // Strain-free reference: no energy, no forces.
//!     let w0 = el.force_and_tangent(&q0, &mut f, &mut k).unwrap();
//!     assert!(w0.abs() < 1e-12 && f.iter().all(|x| x.abs() < 1e-9));
//!
//!     // A rigid motion stores no energy.
//!     let rot = Rotation3::from_euler_angles(0.3, -0.2, 0.7);
//!     let moved: Vec<f64> = q0
//!         .chunks_exact(3)
//!         .flat_map(|x| {
//!             let y = rot * Vector3::new(x[0], x[1], x[2]) + Vector3::new(0.1, 0.2, 0.3);
//!             [y.x, y.y, y.z]
//!         })
//!         .collect();
//!     assert!(el.energy(&moved).unwrap().abs() < 1e-9);
//!
//!     // The fast path's forces and tangent equal the oracle's.
//!     let q: Vec<f64> = q0.iter().enumerate().map(|(i, x)| x + 0.05 * (i as f64).sin()).collect();
//!     let w = el.force_and_tangent(&q, &mut f, &mut k).unwrap();
//!     let (wo, fo, ko) = oracle(&el, &q);
//!     let close = |a: &[f64], b: &[f64]| {
//!         let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
//!         a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-10 * scale)
//!     };
//!     assert!((w - wo).abs() <= 1e-10 * wo.abs());
//!     assert!(close(&f, &fo) && close(&k, &ko));
//! }
//! ```
