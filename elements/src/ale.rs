//! The ALE-ANCF thin plate: nodes that travel through the material (thesis Section 7).
//!
//! A structured `n_x × n_y` mesh of a thin gradient-deficient interpolation (the 36-dof C¹
//! element of the thesis by default, any thin [`Interpolation`] with nodal `r, r_x, r_y`
//! works) whose node **columns and rows** carry material coordinates `n_i` and `m_j`
//! measured from the corner of the plate (the *head point*): element `(i, j)` occupies the
//! material rectangle `[n_i, n_{i+1}] × [m_j, m_{j+1}]`, and its generalized coordinates are
//! (thesis eq. 7.24)
//!
//! ```text
//! q = [q_e; q_l],   q_e = [r₁, r₁,x, r₁,y, …, r₄, r₄,x, r₄,y],   q_l = [n₁, n₂, m₁, m₂].
//! ```
//!
//! The position of the material point `(n, m)` is `r = N_e(ξ, η; L, W) q_e` with the moving
//! isoparametric map and side lengths (eq. 7.25–7.27)
//!
//! ```text
//! ξ = (2n − n₁ − n₂)/(n₂ − n₁),   η = (2m − m₁ − m₂)/(m₂ − m₁),   L = n₂ − n₁,   W = m₂ − m₁.
//! ```
//!
//! Everything below is that one map, written once over dual numbers
//! ([`ancf_core::interpolation::shape_values`], [`ancf_core::interpolation::shape_derivatives`]):
//!
//! * **Elastic energy**: the Kirchhoff energy of the thin plates ([`Kirchhoff`], eq. 6.18–6.21)
//!   over the element's material rectangle, `U_e = Σ_g w_g (L W / 4) ψ(r_x, r_y, r_xx, r_yy, r_xy)`,
//!   as a function of `q_e` **and** `L, W`; its gradient and Hessian come from AD in two
//!   stages joined by the chain rule: second-order duals over `(L, W)` for the shape
//!   functions at each point, second-order duals over the 15 kinematic components and `L, W`
//!   for the density. The reference configuration is the flat material plane
//!   (`R_x = e₁`, `R_y = e₂`), so the plate is strain-free at `q_e = q_e⁰(n, m)` for any
//!   material coordinates.
//! * **Inertia** (eq. 7.28–7.36): the velocity and acceleration of the material point, at
//!   fixed `(n, m)`, are the first and second derivatives of `r` along the trajectory
//!   `q(τ) = q + τ q̇ + ½ τ² q̈` (one second-order dual number), so `ṙ = Ñ q̇` and
//!   `r̈ = Ñ q̈ + r̈_p` with `Ñ = [N_e, ∂r/∂q_l]` (eq. 7.30; the columns `∂r/∂q_l` by
//!   first-order duals over `q_l`) and the quadratic-velocity term `r̈_p` of eq. 7.31–7.32
//!   without writing `N_qt, N_qq, N_tt` by hand. The generalized inertia force is
//!   `ρ h ∫ Ñᵀ r̈ dA` (eq. 7.34) and the mass matrix `M(q) = ρ h ∫ Ñᵀ Ñ dA` (eq. 7.36). Summed
//!   over a C¹ mesh this equals Lagrange's equations `d/dt ∂T/∂q̇ − ∂T/∂q` of the kinetic
//!   energy `T = ½ ρ h ∫ |ṙ|² dA` (the velocity is continuous across the moving element
//!   boundaries, so the boundary terms of the moving domains cancel) provided the integrals
//!   are exact: the inertia uses `p + 1` Gauss points per direction for shape functions of
//!   degree `p` (exact for `|ṙ|²`, of degree `2p`; with the 3 × 3 rule of the stiffness
//!   the two forms differ by about 1 %, the quadrature error of `|ṙ|²`). The tests
//!   check Lagrange's equations against finite differences of `T`. The Jacobians of the inertia force with respect to
//!   `q` and `q̇` come from one more dual level over the whole evaluation.
//!
//! The boundary material coordinates `n₀, n_{n_x}, m₀, m_{n_y}` are fixed (the plate keeps
//! its material); interior ones are unknowns that a constraint must drive (thesis eq. 7.37,
//! [`ancf_core::lagrangian::PrescribedCoordinate`]) — left free, a node can slide through
//! the material of an unstrained plate at no cost, and the static problem is singular.
//! Nodes are shared between elements, which is the thesis's constraint-based assembly
//! (positions and slopes of coincident nodes tied) with the ties eliminated.

use crate::interpolations::Thin36C1;
use crate::kirchhoff::{CurvatureMeasure, Kirchhoff, KirchhoffPoint, Parts};
use crate::plate::{thin_plate, ThinPlateOptions};
use ancf_core::density::Density;
use ancf_core::frame::SurfaceFrame;
use ancf_core::interpolation::{shape_derivatives, shape_values, Interpolation};
use ancf_core::lagrangian::LagrangianSystem;
use ancf_core::material::Elastic;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::{Const, Vector3, U1};
use ancf_core::num_dual::{Derivative, Dual, Dual2, Dual2Vec, Dual64, DualVec};
use ancf_core::quadrature::{gauss_legendre, CellRule};
use ancf_core::scalar::{c, DualNum, Scalar};
use ancf_core::system::SystemError;
use std::marker::PhantomData;

/// Directions per dual evaluation of the inertia Jacobians.
const LANES: usize = 8;
/// The dual number of those evaluations.
type Lanes = DualVec<f64, Const<LANES>>;
/// Number of material coordinates of an element: `[n₁, n₂, m₁, m₂]`.
const N_MATERIAL: usize = 4;
/// Kinematic vectors of the Kirchhoff density: `r_x, r_y, r_xx, r_yy, r_xy`.
const KINEMATIC: [[u8; 3]; 5] = [[1, 0, 0], [0, 1, 0], [2, 0, 0], [0, 2, 0], [1, 1, 0]];
/// Inputs of the density stage: 15 kinematic components and the half extents.
const N_STAGE: usize = 17;

/// An ALE-ANCF thin plate on a structured mesh (see the module docs).
#[derive(Clone, Debug)]
pub struct AlePlate<I: Interpolation = Thin36C1> {
    nx: usize,
    ny: usize,
    kirchhoff: Kirchhoff,
    point: KirchhoffPoint,
    rule: CellRule,
    /// The rule of the kinetic energy and inertia: exact for the products of shape
    /// functions and their material-coordinate derivatives (degree `2p` per direction for
    /// shape functions of degree `p`: `p + 1` Gauss points; the element is a rectangle of
    /// the material plane, so the area element is constant).
    inertia_rule: CellRule,
    /// Per point of `rule`, per kinematic vector of [`KINEMATIC`] and shape function: the
    /// shape-function derivative for unit half extents, and the powers of `(L/2, W/2)` that
    /// scale it (`s_x^{f_x − d_x} s_y^{f_y − d_y}` for the dof's functional `f` and the
    /// derivative `d`, the scaling of [`shape_derivatives`]).
    reference_derivatives: Vec<Vec<(f64, [i32; 2])>>,
    density: f64,
    thickness: f64,
    /// Gauss points per direction of the elastic energy.
    gauss: usize,
    /// Nodal vectors per node.
    per_node: usize,
    _interpolation: PhantomData<I>,
}

impl<I: Interpolation> AlePlate<I> {
    /// An `nx × ny` plate of thickness `h` and material `material` (`material.density` is
    /// the mass density), Kirchhoff energy with the thesis's curvature measure (eq. 6.21)
    /// integrated by the `gauss × gauss` rule.
    pub fn new(
        nx: usize,
        ny: usize,
        thickness: f64,
        material: Elastic,
        gauss: usize,
    ) -> Result<Self, String> {
        material.validate()?;
        if nx == 0 || ny == 0 {
            return Err(format!(
                "ALE plate: the mesh needs at least one element per direction, got {nx} × {ny}"
            ));
        }
        if !(thickness.is_finite() && thickness > 0.0) {
            return Err(format!("ALE plate: thickness must be positive, got {thickness}"));
        }
        if gauss == 0 {
            return Err("ALE plate: the Gauss rule needs at least one point".into());
        }
        if I::N_NODES != 4 || I::N_SHAPE % 4 != 0 {
            return Err(format!(
                "ALE plate: {} is not a four-node plate interpolation",
                I::NAME
            ));
        }
        let per_node = I::N_SHAPE / 4;
        for (k, dof) in I::DOFS.iter().enumerate() {
            if dof.node != k / per_node || dof.functional != I::DOFS[k % per_node].functional {
                return Err(format!(
                    "ALE plate: {} does not have the same nodal vectors at every node",
                    I::NAME
                ));
            }
            if dof.functional.dz != 0 {
                return Err(format!("ALE plate: {} has slopes through the thickness", I::NAME));
            }
        }
        let e1 = Vector3::x();
        let e2 = Vector3::y();
        let point = KirchhoffPoint {
            frame: SurfaceFrame::new(&e1, &e2)?,
            metric0: [1.0, 1.0, 0.0],
            curvature0: [0.0; 3],
            area0_sq: 1.0,
        };
        let r = gauss_legendre(gauss);
        let degree = |axis: usize| I::MONOMIALS.iter().map(|m| m[axis] as usize).max().unwrap_or(0);
        let inertia_rule = CellRule::surface(&gauss_legendre(degree(0) + 1), &gauss_legendre(degree(1) + 1));
        let rule = CellRule::surface(&r, &r);
        let reference_derivatives = rule
            .points
            .iter()
            .map(|xi| {
                let sd = shape_derivatives::<I, f64>(*xi, [1.0, 1.0, 0.5 * thickness]);
                KINEMATIC
                    .iter()
                    .flat_map(|d| {
                        let values = sd.derivative(*d).to_vec();
                        values.into_iter().zip(I::DOFS).map(move |(v, dof)| {
                            let f = dof.functional;
                            (v, [f.dx as i32 - d[0] as i32, f.dy as i32 - d[1] as i32])
                        })
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            nx,
            ny,
            reference_derivatives,
            kirchhoff: Kirchhoff {
                material,
                thickness,
                curvature: CurvatureMeasure::Thesis,
                parts: Parts {
                    membrane: true,
                    bending: true,
                },
            },
            point,
            rule,
            inertia_rule,
            density: material.density,
            thickness,
            gauss,
            per_node,
            _interpolation: PhantomData,
        })
    }

    /// The mass density `ρ` (kg/m³).
    pub fn mass_density(&self) -> f64 {
        self.density
    }
    /// Elements along `x` and `y`.
    pub fn mesh(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }
    /// Number of nodes, `(n_x + 1)(n_y + 1)`, numbered row by row: node `(i, j)` is
    /// `j (n_x + 1) + i`.
    pub fn n_nodes(&self) -> usize {
        (self.nx + 1) * (self.ny + 1)
    }
    /// Nodal vectors per node (3 for `r, r_x, r_y`).
    pub fn vectors_per_node(&self) -> usize {
        self.per_node
    }
    /// Number of ANCF coordinates (three per nodal vector).
    pub fn n_ancf(&self) -> usize {
        3 * self.per_node * self.n_nodes()
    }
    /// Number of coordinates: the ANCF ones, then `n₀ … n_{n_x}`, then `m₀ … m_{n_y}`.
    pub fn n_coordinates(&self) -> usize {
        self.n_ancf() + self.nx + self.ny + 2
    }
    /// Coordinate index of component `component` of nodal vector `vector` (0: `r`, 1: `r_x`,
    /// 2: `r_y`) at node `node`.
    pub fn vector_coordinate(&self, node: usize, vector: usize, component: usize) -> usize {
        (node * self.per_node + vector) * 3 + component
    }
    /// Coordinate index of the material coordinate `n_i` of node column `i`.
    pub fn column_coordinate(&self, i: usize) -> usize {
        self.n_ancf() + i
    }
    /// Coordinate index of the material coordinate `m_j` of node row `j`.
    pub fn row_coordinate(&self, j: usize) -> usize {
        self.n_ancf() + self.nx + 1 + j
    }

    /// The undeformed configuration for the material coordinates `columns` (`n₀ … n_{n_x}`)
    /// and `rows` (`m₀ … m_{n_y}`): nodes at `(n_i, m_j, 0)`, slopes `e₁, e₂` (and zero
    /// higher derivatives).
    pub fn reference_coordinates(&self, columns: &[f64], rows: &[f64]) -> Result<Vec<f64>, String> {
        check_increasing("column", columns, self.nx + 1)?;
        check_increasing("row", rows, self.ny + 1)?;
        let mut q = vec![0.0; self.n_coordinates()];
        for (j, &row) in rows.iter().enumerate() {
            for (i, &column) in columns.iter().enumerate() {
                let node = j * (self.nx + 1) + i;
                for (f, dof) in I::DOFS[..self.per_node].iter().enumerate() {
                    let value = match (dof.functional.dx, dof.functional.dy) {
                        (0, 0) => [column, row, 0.0],
                        (1, 0) => [1.0, 0.0, 0.0],
                        (0, 1) => [0.0, 1.0, 0.0],
                        _ => [0.0; 3],
                    };
                    for (k, v) in value.iter().enumerate() {
                        q[self.vector_coordinate(node, f, k)] = *v;
                    }
                }
            }
        }
        q[self.n_ancf()..self.n_ancf() + self.nx + 1].copy_from_slice(columns);
        q[self.n_ancf() + self.nx + 1..].copy_from_slice(rows);
        Ok(q)
    }

    /// The global coordinates of element `(i, j)`, in the element order `[q_e; n₁, n₂, m₁, m₂]`.
    pub fn element_coordinates(&self, i: usize, j: usize) -> Vec<usize> {
        let mut out = Vec::with_capacity(3 * I::N_SHAPE + N_MATERIAL);
        for dof in I::DOFS {
            let p = I::NODES[dof.node];
            let node = (j + usize::from(p[1] > 0.0)) * (self.nx + 1) + i + usize::from(p[0] > 0.0);
            let f = I::DOFS[..self.per_node]
                .iter()
                .position(|d| d.functional == dof.functional)
                .expect("checked in new");
            for k in 0..3 {
                out.push(self.vector_coordinate(node, f, k));
            }
        }
        out.extend([
            self.column_coordinate(i),
            self.column_coordinate(i + 1),
            self.row_coordinate(j),
            self.row_coordinate(j + 1),
        ]);
        out
    }

    fn elements(&self) -> impl Iterator<Item = Vec<usize>> + '_ {
        (0..self.ny).flat_map(move |j| (0..self.nx).map(move |i| self.element_coordinates(i, j)))
    }

    /// The position of the material point `(n, m)` of an element with coordinates `z`
    /// (eq. 7.25–7.27), on any scalar.
    fn position<T: Scalar>(&self, z: &[T], n: T, m: T) -> Vector3<T> {
        let nq = 3 * I::N_SHAPE;
        let (n1, n2, m1, m2) = (z[nq], z[nq + 1], z[nq + 2], z[nq + 3]);
        let xi = (n * 2.0 - n1 - n2) / (n2 - n1);
        let eta = (m * 2.0 - m1 - m2) / (m2 - m1);
        let s = [(n2 - n1) * 0.5, (m2 - m1) * 0.5, c(0.5 * self.thickness)];
        let shapes = shape_values::<I, T>([xi, eta, T::zero()], s);
        let mut r = Vector3::zeros();
        for (k, nk) in shapes.iter().enumerate() {
            r += Vector3::new(z[3 * k], z[3 * k + 1], z[3 * k + 2]) * *nk;
        }
        r
    }

    /// The position of the material point `(n, m)` for the global coordinates `q`.
    pub fn position_at(&self, q: &[f64], n: f64, m: f64) -> Option<Vector3<f64>> {
        let cols = &q[self.n_ancf()..self.n_ancf() + self.nx + 1];
        let rows = &q[self.n_ancf() + self.nx + 1..];
        let i = (0..self.nx).find(|&i| n >= cols[i] && n <= cols[i + 1])?;
        let j = (0..self.ny).find(|&j| m >= rows[j] && m <= rows[j + 1])?;
        let z: Vec<f64> = self.element_coordinates(i, j).iter().map(|&g| q[g]).collect();
        Some(self.position(&z, n, m))
    }

    /// Checks that every element keeps a positive size.
    fn check_sizes(&self, q: &[f64]) -> Result<(), SystemError> {
        for (label, start, count) in [
            ("column", self.n_ancf(), self.nx + 1),
            ("row", self.n_ancf() + self.nx + 1, self.ny + 1),
        ] {
            let x = &q[start..start + count];
            for k in 0..count - 1 {
                if x[k + 1].partial_cmp(&x[k]) != Some(std::cmp::Ordering::Greater) {
                    return Err(SystemError {
                        message: format!(
                            "ALE plate: material {label} coordinates {k} and {} cross ({} and {}): an element has no size",
                            k + 1,
                            x[k],
                            x[k + 1]
                        ),
                    });
                }
            }
        }
        if q.iter().any(|x| !x.is_finite()) {
            return Err(SystemError {
                message: "ALE plate: non-finite coordinates".into(),
            });
        }
        Ok(())
    }

    /// Elastic energy of one element with coordinates `z` and, if asked, its gradient and
    /// Hessian over `z` (row-major), by the two AD stages of the module docs.
    fn element_energy(&self, z: &[f64], grad: Option<&mut [f64]>, hess: Option<&mut [f64]>) -> f64 {
        type S2 = Dual2Vec<f64, Const<2>>;
        type S17 = Dual2Vec<f64, Const<N_STAGE>>;
        let nq = 3 * I::N_SHAPE;
        let ne = nq + N_MATERIAL;
        let sx = 0.5 * (z[nq + 1] - z[nq]);
        let sy = 0.5 * (z[nq + 3] - z[nq + 2]);
        let half = [
            S2::new(
                sx,
                Derivative::derivative_generic(U1, Const::<2>, 0),
                Derivative::none(),
            ),
            S2::new(
                sy,
                Derivative::derivative_generic(U1, Const::<2>, 1),
                Derivative::none(),
            ),
            S2::from_re(0.5 * self.thickness),
        ];
        // d(z38)/d(z40): the half extents from the material coordinates.
        let ds = [[-0.5, 0.5, 0.0, 0.0], [0.0, 0.0, -0.5, 0.5]];
        let mut energy = 0.0;
        let n38 = nq + 2;
        let mut g38 = vec![0.0; n38];
        let mut h38 = vec![0.0; n38 * n38];
        let mut jac = vec![0.0; N_STAGE * n38];
        for (p, w) in self.rule.weights.iter().enumerate() {
            let table = &self.reference_derivatives[p];
            let ns = I::N_SHAPE;
            let scaled = |d: usize, shape: usize| -> S2 {
                let (value, [ex, ey]) = table[d * ns + shape];
                half[0].powi(ex) * half[1].powi(ey) * value
            };
            // Kinematic components k_{d,c} = Σ_I N_I^d q_{I,c} and their (L, W) derivatives.
            let mut u = [0.0; N_STAGE];
            let mut du = [[0.0; 2]; 15];
            let mut d2u = [[[0.0; 2]; 2]; 15];
            jac.iter_mut().for_each(|x| *x = 0.0);
            for d in 0..KINEMATIC.len() {
                for shape in 0..ns {
                    let bi = scaled(d, shape);
                    let g = bi.v1.unwrap_generic(U1, Const::<2>);
                    let h = bi.v2.unwrap_generic(Const::<2>, Const::<2>);
                    for comp in 0..3 {
                        let row = 3 * d + comp;
                        let qv = z[3 * shape + comp];
                        u[row] += bi.re * qv;
                        jac[row * n38 + 3 * shape + comp] = bi.re;
                        for a in 0..2 {
                            du[row][a] += g[a] * qv;
                            for b2 in 0..2 {
                                d2u[row][a][b2] += h[(a, b2)] * qv;
                            }
                        }
                    }
                }
            }
            u[15] = sx;
            u[16] = sy;
            for row in 0..15 {
                jac[row * n38 + nq] = du[row][0];
                jac[row * n38 + nq + 1] = du[row][1];
            }
            jac[15 * n38 + nq] = 1.0;
            jac[16 * n38 + nq + 1] = 1.0;
            // Density stage over (k, L/2, W/2).
            let x: Vec<S17> = (0..N_STAGE)
                .map(|k| {
                    S17::new(
                        u[k],
                        Derivative::derivative_generic(U1, Const::<N_STAGE>, k),
                        Derivative::none(),
                    )
                })
                .collect();
            let e = self.density_at(&x) * (x[15] * x[16] * *w);
            energy += e.re;
            if grad.is_none() && hess.is_none() {
                continue;
            }
            let eg = e.v1.unwrap_generic(U1, Const::<N_STAGE>);
            let eh = e.v2.unwrap_generic(Const::<N_STAGE>, Const::<N_STAGE>);
            // g38 += Jᵀ e_u; h38 += Jᵀ e_uu J + Σ_k e_k ∂²u_k/∂z².
            for a in 0..n38 {
                let mut s = 0.0;
                for k in 0..N_STAGE {
                    s += jac[k * n38 + a] * eg[k];
                }
                g38[a] += s;
            }
            if hess.is_some() {
                let mut hj = vec![0.0; N_STAGE * n38];
                for k in 0..N_STAGE {
                    for l in 0..N_STAGE {
                        let hkl = eh[(k, l)];
                        if hkl != 0.0 {
                            for b2 in 0..n38 {
                                hj[k * n38 + b2] += hkl * jac[l * n38 + b2];
                            }
                        }
                    }
                }
                for k in 0..N_STAGE {
                    for a in 0..n38 {
                        let jka = jac[k * n38 + a];
                        if jka != 0.0 {
                            for b2 in 0..n38 {
                                h38[a * n38 + b2] += jka * hj[k * n38 + b2];
                            }
                        }
                    }
                }
                for d in 0..KINEMATIC.len() {
                    for comp in 0..3 {
                        let row = 3 * d + comp;
                        let ek = eg[row];
                        for shape in 0..ns {
                            let g = scaled(d, shape).v1.unwrap_generic(U1, Const::<2>);
                            let qi = 3 * shape + comp;
                            for a in 0..2 {
                                h38[qi * n38 + nq + a] += ek * g[a];
                                h38[(nq + a) * n38 + qi] += ek * g[a];
                            }
                        }
                        for a in 0..2 {
                            for b2 in 0..2 {
                                h38[(nq + a) * n38 + nq + b2] += ek * d2u[row][a][b2];
                            }
                        }
                    }
                }
            }
        }
        // Map (q_e, L/2, W/2) to (q_e, n₁, n₂, m₁, m₂).
        let map = |a: usize, target: usize| -> f64 {
            // ∂z38_a / ∂z40_target
            if a < nq {
                f64::from(u8::from(a == target))
            } else if target >= nq {
                ds[a - nq][target - nq]
            } else {
                0.0
            }
        };
        if let Some(g) = grad {
            for t in 0..ne {
                g[t] = if t < nq {
                    g38[t]
                } else {
                    (0..2).map(|a| g38[nq + a] * ds[a][t - nq]).sum()
                };
            }
        }
        if let Some(h) = hess {
            for t1 in 0..ne {
                for t2 in 0..ne {
                    let mut s = 0.0;
                    let r1: Vec<usize> = if t1 < nq { vec![t1] } else { vec![nq, nq + 1] };
                    let r2: Vec<usize> = if t2 < nq { vec![t2] } else { vec![nq, nq + 1] };
                    for &a in &r1 {
                        for &b2 in &r2 {
                            s += map(a, t1) * h38[a * n38 + b2] * map(b2, t2);
                        }
                    }
                    h[t1 * ne + t2] = s;
                }
            }
        }
        energy
    }

    /// The Kirchhoff density at the kinematic components `x[0..15]` (`r_x, r_y, r_xx, r_yy,
    /// r_xy`), any scalar.
    fn density_at<D: Scalar>(&self, x: &[D]) -> D {
        let v = |k: usize| Vector3::new(x[3 * k], x[3 * k + 1], x[3 * k + 2]);
        let (rx, ry) = (v(0), v(1));
        let normal = rx.cross(&ry);
        let inv = [
            rx.dot(&rx),
            ry.dot(&ry),
            rx.dot(&ry),
            v(2).dot(&normal),
            v(3).dot(&normal),
            v(4).dot(&normal),
        ];
        self.kirchhoff.density(&inv, &self.point)
    }

    /// The inertia of one element on any scalar: the generalized inertia force
    /// `ρ h ∫ Ñᵀ r̈ dA` (eq. 7.34, added to `force`) and the kinetic energy `½ ρ h ∫ |ṙ|² dA`
    /// (returned), for coordinates `z`, velocities `v`, accelerations `a`.
    fn element_inertia<D: Scalar>(&self, z: &[D], v: &[D], a: &[D], force: &mut [D]) -> D {
        let nq = 3 * I::N_SHAPE;
        let (n1, n2, m1, m2) = (z[nq], z[nq + 1], z[nq + 2], z[nq + 3]);
        let sx = (n2 - n1) * 0.5;
        let sy = (m2 - m1) * 0.5;
        let trajectory: Vec<Dual2<D>> = (0..z.len()).map(|k| Dual2::new(z[k], v[k], a[k])).collect();
        let seeded: Vec<Vec<Dual<D>>> = (0..N_MATERIAL)
            .map(|l| {
                (0..z.len())
                    .map(|k| {
                        if k == nq + l {
                            Dual::new(z[k], D::one())
                        } else {
                            Dual::from_re(z[k])
                        }
                    })
                    .collect()
            })
            .collect();
        let mut kinetic = D::zero();
        for (xi, w) in self.inertia_rule.points.iter().zip(&self.inertia_rule.weights) {
            // The material point of the quadrature point (it moves with the element).
            let n = n1 + sx * (1.0 + xi[0]);
            let m = m1 + sy * (1.0 + xi[1]);
            let weight = sx * sy * (self.density * self.thickness * w);
            let r = self.position(&trajectory, Dual2::from_re(n), Dual2::from_re(m));
            let velocity = Vector3::new(r.x.v1, r.y.v1, r.z.v1);
            let acceleration = Vector3::new(r.x.v2, r.y.v2, r.z.v2);
            kinetic += velocity.dot(&velocity) * weight * 0.5;
            // Ñ = [N_e, ∂r/∂q_l]: the scalar shape functions, and one dual per material coordinate.
            let shapes =
                shape_values::<I, D>([c(xi[0]), c(xi[1]), D::zero()], [sx, sy, c(0.5 * self.thickness)]);
            for (k, nk) in shapes.iter().enumerate() {
                for comp in 0..3 {
                    force[3 * k + comp] += *nk * acceleration[comp] * weight;
                }
            }
            for (l, seeded) in seeded.iter().enumerate() {
                let dr = self.position(seeded, Dual::from_re(n), Dual::from_re(m));
                let column = Vector3::new(dr.x.eps, dr.y.eps, dr.z.eps);
                force[nq + l] += column.dot(&acceleration) * weight;
            }
        }
        kinetic
    }

    /// The mass matrix `ρ h ∫ Ñᵀ Ñ dA` of one element (eq. 7.36), row-major.
    fn element_mass(&self, z: &[f64]) -> Vec<f64> {
        let nq = 3 * I::N_SHAPE;
        let ne = nq + N_MATERIAL;
        let sx = 0.5 * (z[nq + 1] - z[nq]);
        let sy = 0.5 * (z[nq + 3] - z[nq + 2]);
        let mut mass = vec![0.0; ne * ne];
        let mut g = vec![[0.0; 3]; ne];
        for (xi, w) in self.inertia_rule.points.iter().zip(&self.inertia_rule.weights) {
            let n = z[nq] + sx * (1.0 + xi[0]);
            let m = z[nq + 2] + sy * (1.0 + xi[1]);
            let weight = sx * sy * self.density * self.thickness * w;
            let shapes = shape_values::<I, f64>([xi[0], xi[1], 0.0], [sx, sy, 0.5 * self.thickness]);
            g.iter_mut().for_each(|x| *x = [0.0; 3]);
            for (k, nk) in shapes.iter().enumerate() {
                for comp in 0..3 {
                    g[3 * k + comp][comp] = *nk;
                }
            }
            for l in 0..N_MATERIAL {
                let seeded: Vec<Dual64> = (0..ne)
                    .map(|k| {
                        if k == nq + l {
                            Dual64::new(z[k], 1.0)
                        } else {
                            Dual64::from_re(z[k])
                        }
                    })
                    .collect();
                let dr = self.position(&seeded, Dual64::from_re(n), Dual64::from_re(m));
                g[nq + l] = [dr.x.eps, dr.y.eps, dr.z.eps];
            }
            for a in 0..ne {
                for b in 0..ne {
                    let dot = g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2];
                    mass[a * ne + b] += weight * dot;
                }
            }
        }
        mass
    }

    /// Elastic energy `U(q)` of the plate.
    pub fn strain_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
        self.check_sizes(q)?;
        Ok(self
            .elements()
            .map(|ids| {
                let z: Vec<f64> = ids.iter().map(|&g| q[g]).collect();
                self.element_energy(&z, None, None)
            })
            .sum())
    }

    /// Kinetic energy `T(q, q̇) = ½ ρ h ∫ |ṙ|² dA` of the plate.
    pub fn kinetic_energy(&self, q: &[f64], v: &[f64]) -> Result<f64, SystemError> {
        self.check_sizes(q)?;
        let mut scratch = vec![0.0; 3 * I::N_SHAPE + N_MATERIAL];
        Ok(self
            .elements()
            .map(|ids| {
                let z: Vec<f64> = ids.iter().map(|&g| q[g]).collect();
                let vz: Vec<f64> = ids.iter().map(|&g| v[g]).collect();
                let zero = vec![0.0; ids.len()];
                self.element_inertia(&z, &vz, &zero, &mut scratch)
            })
            .sum())
    }

    /// Internal forces `Q_e = ∂U/∂q` (added to `f`) and, if asked, the tangent `∂²U/∂q²`
    /// (added to the dense row-major `k`) over all coordinates.
    pub fn add_internal(
        &self,
        q: &[f64],
        f: &mut [f64],
        mut k: Option<&mut [f64]>,
    ) -> Result<f64, SystemError> {
        self.check_sizes(q)?;
        let nc = self.n_coordinates();
        let ne = 3 * I::N_SHAPE + N_MATERIAL;
        let mut g = vec![0.0; ne];
        let mut h = vec![0.0; ne * ne];
        let mut energy = 0.0;
        for ids in self.elements() {
            let z: Vec<f64> = ids.iter().map(|&i| q[i]).collect();
            energy += self.element_energy(&z, Some(&mut g), k.is_some().then_some(&mut h[..]));
            for (a, &ga) in ids.iter().enumerate() {
                f[ga] += g[a];
                if let Some(k) = k.as_deref_mut() {
                    for (b, &gb) in ids.iter().enumerate() {
                        k[ga * nc + gb] += h[a * ne + b];
                    }
                }
            }
        }
        Ok(energy)
    }

    /// Generalized inertia forces `M(q) q̈ + Q_p(q, q̇)` (added to `f`) and, if asked, their
    /// Jacobians `∂/∂q`, `∂/∂q̇` (by one more dual level) and `∂/∂q̈ = M(q)` (added to the
    /// dense row-major `jac = [k, c, m]`).
    pub fn add_inertia(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        f: &mut [f64],
        mut jac: Option<[&mut [f64]; 3]>,
    ) -> Result<f64, SystemError> {
        self.check_sizes(q)?;
        let nc = self.n_coordinates();
        let ne = 3 * I::N_SHAPE + N_MATERIAL;
        let mut kinetic = 0.0;
        let mut fe = vec![0.0; ne];
        for ids in self.elements() {
            let z: Vec<f64> = ids.iter().map(|&i| q[i]).collect();
            let vz: Vec<f64> = ids.iter().map(|&i| v[i]).collect();
            let az: Vec<f64> = ids.iter().map(|&i| a[i]).collect();
            fe.iter_mut().for_each(|x| *x = 0.0);
            kinetic += self.element_inertia(&z, &vz, &az, &mut fe);
            for (x, &g) in ids.iter().enumerate() {
                f[g] += fe[x];
            }
            let Some([k, cm, m]) = jac.as_mut() else { continue };
            // Columns of ∂F/∂q and ∂F/∂q̇ in chunks of LANES directions, one dual evaluation each.
            let lift = |x: &[f64], offset: usize, chunk: usize| -> Vec<Lanes> {
                x.iter()
                    .enumerate()
                    .map(|(i, &xi)| {
                        let global = offset + i;
                        if global >= chunk && global < chunk + LANES {
                            Lanes::new(
                                xi,
                                Derivative::derivative_generic(Const::<LANES>, U1, global - chunk),
                            )
                        } else {
                            Lanes::from_re(xi)
                        }
                    })
                    .collect()
            };
            let mut fd = vec![Lanes::from_re(0.0); ne];
            for chunk in (0..2 * ne).step_by(LANES) {
                fd.iter_mut().for_each(|x| *x = Lanes::from_re(0.0));
                let (zs, vs, as_) = (lift(&z, 0, chunk), lift(&vz, ne, chunk), lift(&az, 2 * ne, chunk));
                self.element_inertia(&zs, &vs, &as_, &mut fd);
                for (row, &gr) in ids.iter().enumerate() {
                    let eps = fd[row].eps.unwrap_generic(Const::<LANES>, U1);
                    for lane in 0..LANES.min(2 * ne - chunk) {
                        let direction = chunk + lane;
                        let target = if direction < ne { &mut **k } else { &mut **cm };
                        target[gr * nc + ids[direction % ne]] += eps[lane];
                    }
                }
            }
            let me = self.element_mass(&z);
            for (row, &gr) in ids.iter().enumerate() {
                for (col, &gc) in ids.iter().enumerate() {
                    m[gr * nc + gc] += me[row * ne + col];
                }
            }
        }
        Ok(kinetic)
    }
}

fn check_increasing(label: &str, x: &[f64], expected: usize) -> Result<(), String> {
    if x.len() != expected {
        return Err(format!(
            "ALE plate: {} material {label} coordinates given, the mesh has {expected}",
            x.len()
        ));
    }
    for k in 1..x.len() {
        if x[k].partial_cmp(&x[k - 1]) != Some(std::cmp::Ordering::Greater) || !x[k].is_finite() {
            return Err(format!(
                "ALE plate: material {label} coordinates must increase, got {} then {}",
                x[k - 1],
                x[k]
            ));
        }
    }
    Ok(())
}

/// An ALE plate with supports and nodal forces, as a [`LagrangianSystem`] over its unknowns.
///
/// The boundary material coordinates are fixed; interior ones are unknowns, to be driven by
/// constraints ([`ancf_core::lagrangian::PrescribedCoordinate`]). Nodal forces act on the
/// node wherever it is in the material (a load that travels with the node, as in the
/// thesis's moving-node example, Section 7.3).
#[derive(Clone, Debug)]
pub struct AleSystem<I: Interpolation = Thin36C1> {
    plate: AlePlate<I>,
    reference: Vec<f64>,
    unknown_of: Vec<Option<usize>>,
    coordinate_of: Vec<usize>,
    forces: Vec<f64>,
}

impl<I: Interpolation> AleSystem<I> {
    /// The plate in the configuration of `columns` and `rows` (material coordinates),
    /// boundary material coordinates fixed.
    pub fn new(plate: AlePlate<I>, columns: &[f64], rows: &[f64]) -> Result<Self, String> {
        let reference = plate.reference_coordinates(columns, rows)?;
        let n = plate.n_coordinates();
        let mut fixed = vec![false; n];
        let (nx, ny) = plate.mesh();
        for g in [
            plate.column_coordinate(0),
            plate.column_coordinate(nx),
            plate.row_coordinate(0),
            plate.row_coordinate(ny),
        ] {
            fixed[g] = true;
        }
        let mut s = Self {
            plate,
            reference,
            unknown_of: vec![None; n],
            coordinate_of: Vec::new(),
            forces: vec![0.0; n],
        };
        s.number(&fixed);
        Ok(s)
    }

    fn number(&mut self, fixed: &[bool]) {
        self.coordinate_of = (0..fixed.len()).filter(|&g| !fixed[g]).collect();
        self.unknown_of = vec![None; fixed.len()];
        for (u, &g) in self.coordinate_of.iter().enumerate() {
            self.unknown_of[g] = Some(u);
        }
    }

    /// Hold the position of node `node` (all three translations).
    pub fn fix_translation(&mut self, node: usize) -> Result<(), String> {
        for k in 0..3 {
            self.fix(node, 0, k)?;
        }
        Ok(())
    }

    /// Hold component `component` of nodal vector `vector` (0: `r`, 1: `r_x`, 2: `r_y`, …
    /// in the interpolation's order) of node `node` at its reference value.
    pub fn fix(&mut self, node: usize, vector: usize, component: usize) -> Result<(), String> {
        if node >= self.plate.n_nodes() || vector >= self.plate.per_node || component > 2 {
            return Err(format!(
                "ALE plate: no component {component} of nodal vector {vector} at node {node} ({} nodes, {} vectors each)",
                self.plate.n_nodes(),
                self.plate.per_node
            ));
        }
        let mut fixed: Vec<bool> = self.unknown_of.iter().map(Option::is_none).collect();
        fixed[self.plate.vector_coordinate(node, vector, component)] = true;
        self.number(&fixed);
        Ok(())
    }

    /// The conventional thin plate of the same interpolation, energy and quadrature with the
    /// nodes placed at the material coordinates `columns` and `rows` (fixed material
    /// coordinates), with the same supports and nodal forces: the model an ALE state is
    /// compared with (thesis Section 7.3).
    pub fn conventional_model(&self, columns: &[f64], rows: &[f64]) -> Result<Model, String> {
        let plate = &self.plate;
        let q0 = plate.reference_coordinates(columns, rows)?;
        let (nx, ny) = plate.mesh();
        let mut b = ModelBuilder::new();
        for &y in rows {
            for &x in columns {
                b.add_node([x, y, 0.0]);
            }
        }
        let options = ThinPlateOptions::gauss(plate.gauss);
        for j in 0..ny {
            for i in 0..nx {
                let ids = plate.element_coordinates(i, j);
                let nq = 3 * I::N_SHAPE;
                let element_q0: Vec<f64> = ids[..nq].iter().map(|&g| q0[g]).collect();
                let element = thin_plate::<I>(
                    plate.kirchhoff.material,
                    plate.thickness,
                    columns[i + 1] - columns[i],
                    rows[j + 1] - rows[j],
                    element_q0,
                    options,
                )?;
                let nodes = I::NODES
                    .iter()
                    .map(|p| (j + usize::from(p[1] > 0.0)) * (nx + 1) + i + usize::from(p[0] > 0.0))
                    .collect();
                b.add_element(Box::new(element), nodes);
            }
        }
        for node in 0..plate.n_nodes() {
            for (f, dof) in I::DOFS[..plate.per_node].iter().enumerate() {
                let fixed: [bool; 3] =
                    std::array::from_fn(|k| self.unknown_of[plate.vector_coordinate(node, f, k)].is_none());
                if fixed.iter().any(|x| *x) {
                    b.fix(node, dof.functional, fixed);
                }
            }
            let force: [f64; 3] = std::array::from_fn(|k| self.forces[plate.vector_coordinate(node, 0, k)]);
            if force.iter().any(|x| *x != 0.0) {
                b.add_nodal_force(node, Vector3::from(force));
            }
        }
        b.build()
    }

    /// Add a force (N) at node `node`.
    pub fn add_nodal_force(&mut self, node: usize, force: [f64; 3]) -> Result<(), String> {
        if node >= self.plate.n_nodes() {
            return Err(format!(
                "ALE plate: node {node} does not exist ({} nodes)",
                self.plate.n_nodes()
            ));
        }
        for (k, fk) in force.iter().enumerate() {
            self.forces[self.plate.vector_coordinate(node, 0, k)] += fk;
        }
        Ok(())
    }

    /// The plate.
    pub fn plate(&self) -> &AlePlate<I> {
        &self.plate
    }
    /// The unknown of global coordinate `g`, if it is free.
    pub fn unknown_of(&self, g: usize) -> Option<usize> {
        self.unknown_of[g]
    }
    /// All coordinates for the unknowns `u` (fixed ones at their reference values).
    pub fn coordinates(&self, u: &[f64]) -> Vec<f64> {
        let mut q = self.reference.clone();
        for (k, &g) in self.coordinate_of.iter().enumerate() {
            q[g] = u[k];
        }
        q
    }
    /// Rates of all coordinates for the unknowns' rates (fixed ones at rest).
    fn rates(&self, du: &[f64]) -> Vec<f64> {
        let mut q = vec![0.0; self.reference.len()];
        for (k, &g) in self.coordinate_of.iter().enumerate() {
            q[g] = du[k];
        }
        q
    }
    fn gather(&self, full: &[f64], out: &mut [f64]) {
        for (k, &g) in self.coordinate_of.iter().enumerate() {
            out[k] = full[g];
        }
    }
    fn gather_matrix(&self, full: &[f64], out: &mut [f64]) {
        let nc = self.reference.len();
        let nu = self.coordinate_of.len();
        for (a, &ga) in self.coordinate_of.iter().enumerate() {
            for (b, &gb) in self.coordinate_of.iter().enumerate() {
                out[a * nu + b] = full[ga * nc + gb];
            }
        }
    }

    fn evaluate(
        &self,
        u: &[f64],
        v: &[f64],
        a: &[f64],
        r: &mut [f64],
        jac: Option<[&mut [f64]; 3]>,
    ) -> Result<f64, SystemError> {
        let nc = self.reference.len();
        let (q, qv, qa) = (self.coordinates(u), self.rates(v), self.rates(a));
        let mut inertia = vec![0.0; nc];
        let mut internal = vec![0.0; nc];
        let norm = |x: &[f64]| -> f64 {
            self.coordinate_of
                .iter()
                .map(|&g| x[g] * x[g])
                .sum::<f64>()
                .sqrt()
        };
        let scale = match jac {
            None => {
                self.plate.add_inertia(&q, &qv, &qa, &mut inertia, None)?;
                self.plate.add_internal(&q, &mut internal, None)?;
                let mut full = vec![0.0; nc];
                for g in 0..nc {
                    full[g] = inertia[g] + internal[g] - self.forces[g];
                }
                self.gather(&full, r);
                norm(&inertia) + norm(&internal) + norm(&self.forces)
            }
            Some([k, c, m]) => {
                let mut kf = vec![0.0; nc * nc];
                let mut cf = vec![0.0; nc * nc];
                let mut mf = vec![0.0; nc * nc];
                self.plate
                    .add_inertia(&q, &qv, &qa, &mut inertia, Some([&mut kf, &mut cf, &mut mf]))?;
                self.plate.add_internal(&q, &mut internal, Some(&mut kf))?;
                let mut full = vec![0.0; nc];
                for g in 0..nc {
                    full[g] = inertia[g] + internal[g] - self.forces[g];
                }
                self.gather(&full, r);
                self.gather_matrix(&kf, k);
                self.gather_matrix(&cf, c);
                self.gather_matrix(&mf, m);
                norm(&inertia) + norm(&internal) + norm(&self.forces)
            }
        };
        Ok(scale)
    }
}

impl<I: Interpolation> LagrangianSystem for AleSystem<I> {
    fn n_unknowns(&self) -> usize {
        self.coordinate_of.len()
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        self.coordinate_of.iter().map(|&g| self.reference[g]).collect()
    }
    fn residual(&self, q: &[f64], v: &[f64], a: &[f64], _t: f64, r: &mut [f64]) -> Result<f64, SystemError> {
        self.evaluate(q, v, a, r, None)
    }
    fn residual_jacobians(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        _t: f64,
        r: &mut [f64],
        k: &mut [f64],
        c: &mut [f64],
        m: &mut [f64],
    ) -> Result<f64, SystemError> {
        self.evaluate(q, v, a, r, Some([k, c, m]))
    }
    fn kinetic_energy(&self, q: &[f64], v: &[f64]) -> Result<f64, SystemError> {
        self.plate.kinetic_energy(&self.coordinates(q), &self.rates(v))
    }
    fn strain_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
        self.plate.strain_energy(&self.coordinates(q))
    }
}
