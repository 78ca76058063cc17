//! Shear and thickness deformable ANCF shell elements: the elastic midplane energy of
//! thesis Section 17 with the locking remedies of Section 18.
//!
//! ```text
//! W = h/2 ∫ ε_mᵀ D_m ε_m dA + h/2 ∫ γ_tᵀ D_γ γ_t dA + h/2 ∫ E ε_zz² dA + 1/2 ∫ κᵀ D_κ κ dA   (17.49)
//! ```
//!
//! All strains are evaluated on the midplane `z = 0` from the kinematic vectors
//! `r_x, r_y, r_z, r_zx = ∂r_z/∂x, r_zy = ∂r_z/∂y`, *relative to the reference
//! configuration* and in the local orthonormal frame of the reference midsurface (see
//! [`ancf_core::frame`]), so that skew, distorted and curved reference elements are
//! strain-free:
//!
//! * membrane `ε_m = [E₁₁, E₂₂, 2E₁₂]` of `E_αβ = ½ (r_α·r_β − R_α·R_β)` (eq. 17.51), a
//!   covariant surface tensor mapped with [`SurfaceFrame::cartesian`];
//! * transverse shear `γ_α = r_α·r_z − R_α·R_z` (eq. 17.52), a covariant surface vector:
//!   Cartesian `γ = P γ_cov / |R_z|` with `P = J⁻¹`, `J_αβ = R_α·e_β` ([`ShellFrame`]);
//! * thickness `ε_zz = ½ (r_z·r_z − R_z·R_z) / (R_z·R_z)` (eq. 17.53; the thesis's
//!   `½ (r_z·r_z − 1)` when `R_z` is a unit vector, as for references built with
//!   [`ancf_core::geometry::BilinearQuad`]);
//! * curvature `K_αβ = −½ (r_zα·r_β + r_zβ·r_α) − (same of the reference)` (eq. 17.54),
//!   a covariant surface tensor, Voigt `κ = [K₁₁, K₂₂, 2K₁₂]`. Eq. 17.54 prints
//!   `κ_xy = −r_zx·r_y − r_zy·r_x` next to the Voigt entry `2κ_xy`; the factor ½ here
//!   makes `2K₁₂ = 2w_xy` for a small deflection `w`, as for the thin plate (eq. 6.21).
//!
//! Constitutive matrices of eq. 17.55: plane stress `D_m`, `D_γ = G diag(5/6, 5/6)`,
//! `E` for `ε_zz`, `D_κ = h³/12 D_m`.
//!
//! The invariants (see [`ancf_core::invariant`]) are nine dot products: `r_x·r_x, r_y·r_y,
//! r_x·r_y, r_x·r_z, r_y·r_z, r_z·r_z, r_zx·r_x, r_zy·r_y, r_zx·r_y + r_zy·r_x`.
//!
//! Locking remedies (thesis Table 3) split the energy into terms with their own rules
//! ([`Remedy`]); the assumed natural strain of Section 18.2 (MITC8, eq. 18.56–18.57) is
//! the density [`AnsShear`] with kinematic vectors at fixed tying points. The assumed
//! thickness strain proposed in thesis Section 19.3 against curvature thickness locking
//! ([`ShellOptions::thickness_ans`]) is the density [`AnsThickness`], `r_z·r_z` sampled at
//! the nodes and interpolated with the element's shape functions.

use crate::kirchhoff::plane_stress_energy;
use ancf_core::compose::Composite;
use ancf_core::density::{Density, KinematicVector, Prepared, Site};
use ancf_core::element::AncfElement;
use ancf_core::frame::SurfaceFrame;
use ancf_core::interpolation::{shape_derivatives, Interpolation, ShapeDerivatives};
use ancf_core::invariant::{InvariantTerm, Invariants, Primitive};
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{Matrix2, Vector3};
use ancf_core::quadrature::{gauss_legendre, CellRule};
use ancf_core::scalar::Scalar;
use ancf_core::stress::energy_gradient;
use ancf_core::stress::{
    arguments_at, inplane_points, recover_density, ElementRecovery, LocalState, RecoveryContext,
};
use ancf_core::term::Term;
use serde::{Deserialize, Serialize};

/// Shear correction factor `c_xz = c_yz = 5/6` of eq. 17.55.
pub const SHEAR_CORRECTION: f64 = 5.0 / 6.0;

/// The reference surface frame with the map of covariant surface *vectors* to Cartesian
/// components: `v_cart = P v_cov`, `P = J⁻¹`, `J_αβ = R_α · e_β`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellFrame {
    /// The local orthonormal frame `e₁, e₂, e₃` of the reference surface.
    pub surface: SurfaceFrame,
    /// `P = J⁻¹`, row-major.
    pub p: [[f64; 2]; 2],
}

impl ShellFrame {
    /// The frame of the reference tangents `a1 = R_x`, `a2 = R_y`.
    pub fn new(a1: &Vector3<f64>, a2: &Vector3<f64>) -> Result<Self, String> {
        let surface = SurfaceFrame::new(a1, a2)?;
        let j = Matrix2::new(
            a1.dot(&surface.e1),
            a1.dot(&surface.e2),
            a2.dot(&surface.e1),
            a2.dot(&surface.e2),
        );
        let p = j.try_inverse().ok_or("singular reference surface Jacobian")?;
        Ok(Self {
            surface,
            p: [[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]],
        })
    }

    /// Cartesian components of a covariant surface vector `[v₁, v₂]`.
    #[inline]
    pub fn vector<D: Scalar>(&self, v: [D; 2]) -> [D; 2] {
        let p = &self.p;
        [v[0] * p[0][0] + v[1] * p[0][1], v[0] * p[1][0] + v[1] * p[1][1]]
    }
}

/// Which parts of eq. 17.49 a density integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShellParts {
    /// The membrane strains `E₁₁, E₂₂, E₁₂` (eq. 17.51).
    pub membrane: bool,
    /// The transverse shear strains `γ₁, γ₂` (eq. 17.52, with `SHEAR_CORRECTION`).
    pub shear: bool,
    /// The thickness strain `ε_zz` (eq. 17.53).
    pub thickness: bool,
    /// The curvature strains `K₁₁, K₂₂, K₁₂` (eq. 17.54).
    pub bending: bool,
}

impl ShellParts {
    /// Every part: the whole of eq. 17.49.
    pub const ALL: Self = Self {
        membrane: true,
        shear: true,
        thickness: true,
        bending: true,
    };
    /// No part (to be completed with struct update syntax).
    pub const NONE: Self = Self {
        membrane: false,
        shear: false,
        thickness: false,
        bending: false,
    };
}

/// Reference data of the midplane density at an integration point.
#[derive(Clone, Debug)]
pub struct ShellPoint {
    /// The reference frame at the point.
    pub frame: ShellFrame,
    /// The nine invariants in the reference configuration.
    pub inv0: [f64; 9],
    /// `|R_z|`.
    pub rz0: f64,
    /// The linear map of the nine invariants to the Cartesian strains
    /// `[E₁₁, E₂₂, E₁₂, γ₁, γ₂, ε_zz, K₁₁, K₂₂, K₁₂]` ([`Density::linear_map`]): the frame
    /// maps of eq. 17.51–17.54, exact and fixed per point.
    pub strain_map: [[f64; 9]; 9],
    /// `strain_map · inv0`, the strains of the reference invariants (subtracted).
    pub strain0: [f64; 9],
}

impl ShellPoint {
    fn new(frame: ShellFrame, inv0: [f64; 9], rz0: f64) -> Self {
        let t = &frame.surface.to_cartesian;
        let pm = &frame.p;
        let mut l = [[0.0; 9]; 9];
        for r in 0..3 {
            // membrane: E = cartesian(½ Δ[r_x·r_x, r_y·r_y, r_x·r_y])
            for c in 0..3 {
                l[r][c] = 0.5 * t[r][c];
            }
            // curvature: K = cartesian(−Δ[r_zx·r_x, r_zy·r_y, ½ (r_zx·r_y + r_zy·r_x)])
            l[6 + r][6] = -t[r][0];
            l[6 + r][7] = -t[r][1];
            l[6 + r][8] = -0.5 * t[r][2];
        }
        // transverse shear: γ = P Δ[r_x·r_z, r_y·r_z] / |R_z|
        for r in 0..2 {
            for c in 0..2 {
                l[3 + r][3 + c] = pm[r][c] / rz0;
            }
        }
        // thickness: ε_zz = ½ Δ(r_z·r_z) / |R_z|²
        l[5][5] = 0.5 / (rz0 * rz0);
        let strain0 = std::array::from_fn(|r| (0..9).map(|c| l[r][c] * inv0[c]).sum());
        Self {
            frame,
            inv0,
            rz0,
            strain_map: l,
            strain0,
        }
    }
}

/// The elastic midplane density of eq. 17.49 (any subset of its parts).
#[derive(Clone, Debug)]
pub struct ShellMidplane {
    /// Isotropic material.
    pub material: Elastic,
    /// Thickness `h`.
    pub thickness: f64,
    /// Which parts of eq. 17.49 the density integrates.
    pub parts: ShellParts,
}

/// Kinematic vectors `r_x, r_y, r_z, r_zx, r_zy` at the point.
const KINEMATICS: [KinematicVector; 5] = [
    KinematicVector::at_point([1, 0, 0]),
    KinematicVector::at_point([0, 1, 0]),
    KinematicVector::at_point([0, 0, 1]),
    KinematicVector::at_point([1, 0, 1]),
    KinematicVector::at_point([0, 1, 1]),
];

/// The nine invariants of the midplane density.
fn midplane_invariants() -> Invariants {
    let mut inv = Invariants::simple(&[
        Primitive::Dot(0, 0),
        Primitive::Dot(1, 1),
        Primitive::Dot(0, 1),
        Primitive::Dot(0, 2),
        Primitive::Dot(1, 2),
        Primitive::Dot(2, 2),
        Primitive::Dot(3, 0),
        Primitive::Dot(4, 1),
        Primitive::Dot(3, 1),
    ]);
    inv.terms[8].push(InvariantTerm {
        coef: 1.0,
        prim: Primitive::Dot(4, 0),
    });
    inv
}

/// `½ G c (γ₁² + γ₂²)`, the transverse shear energy per unit volume (eq. 17.49, 17.55).
#[inline]
fn shear_energy<D: Scalar>(gamma: [D; 2], m: &Elastic) -> D {
    (gamma[0] * gamma[0] + gamma[1] * gamma[1]) * (0.5 * SHEAR_CORRECTION * m.shear_modulus())
}

impl Density<9> for ShellMidplane {
    type Point = ShellPoint;

    fn name(&self) -> &'static str {
        let p = self.parts;
        match (p.membrane, p.shear, p.thickness, p.bending) {
            (true, true, true, true) => "shell-midplane",
            (true, false, false, false) => "shell-membrane",
            (true, true, false, false) => "shell-membrane-shear",
            (false, true, true, true) => "shell-shear-thickness-bending",
            (false, false, true, true) => "shell-thickness-bending",
            _ => "shell-midplane-part",
        }
    }

    fn kinematics(&self) -> Vec<KinematicVector> {
        KINEMATICS.to_vec()
    }

    fn prepare(&self, _xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<ShellPoint>, String> {
        let frame = ShellFrame::new(&g0[0], &g0[1])?;
        let rz0 = g0[2].norm();
        if !(rz0.is_finite() && rz0 > 0.0) {
            return Err("vanishing reference transverse slope r_z".into());
        }
        // A transverse slope pointing against the normal r_x × r_y of the node ordering
        // makes the element left-handed (z runs against the ordering's normal): rejected
        // rather than silently integrated with an inverted through-thickness map.
        let n0 = g0[0].cross(&g0[1]);
        if g0[2].dot(&n0) <= 1e-12 * rz0 * n0.norm() {
            return Err(format!(
                "left-handed reference: the transverse slope r_z = {:?} points against (or along) the \
                 midplane normal r_x × r_y = {:?} of the node ordering; order the nodes counter-clockwise \
                 seen from the side r_z points to, or flip r_z",
                g0[2].as_slice(),
                n0.as_slice()
            ));
        }
        let invariants = midplane_invariants();
        let mut inv0 = [0.0; 9];
        invariants.eval(g0, &mut inv0);
        Ok(Prepared {
            point: ShellPoint::new(frame, inv0, rz0),
            invariants,
        })
    }

    fn linear_map<'a>(&self, p: &'a ShellPoint) -> Option<&'a [[f64; 9]; 9]> {
        Some(&p.strain_map)
    }

    /// Linear elasticity in the strain components: exactly quadratic.
    fn quadratic(&self) -> bool {
        true
    }

    /// The density of eq. 17.49 over the Cartesian strains `args = L I` (see
    /// [`ShellPoint::strain_map`]).
    fn density<D: Scalar>(&self, args: &[D; 9], p: &ShellPoint) -> D {
        let e = |k: usize| args[k] - p.strain0[k];
        let h = self.thickness;
        let m = &self.material;
        let mut psi = D::zero();
        if self.parts.membrane {
            psi += plane_stress_energy([e(0), e(1), e(2) * 2.0], m) * h;
        }
        if self.parts.shear {
            psi += shear_energy([e(3), e(4)], m) * h;
        }
        if self.parts.thickness {
            let ezz = e(5);
            psi += ezz * ezz * (0.5 * m.young * h);
        }
        if self.parts.bending {
            psi += plane_stress_energy([e(6), e(7), e(8) * 2.0], m) * (h * h * h / 12.0);
        }
        psi
    }

    /// The strains of eq. 17.51–17.54 from the arguments (all of them, whatever
    /// [`ShellParts`] the term integrates) at `z = ζ h/2`: in-plane `E_αβ(z) = E_αβ − z K_αβ`,
    /// `2E_α3 = γ_α`, `E₃₃ = ε_zz`; the stresses of the decoupled law of eq. 17.49/17.55 by AD
    /// of its parts: plane stress `S_αβ`, `S_α3 = G c γ_α` (constant through the thickness, as
    /// the energy assumes), `S₃₃ = E ε_zz`.
    fn local_state(&self, args: &[f64; 9], p: &ShellPoint, zeta: f64) -> Option<LocalState> {
        let e: [f64; 9] = std::array::from_fn(|k| args[k] - p.strain0[k]);
        let z = 0.5 * zeta * self.thickness;
        let m = &self.material;
        let inplane = [e[0] - z * e[6], e[1] - z * e[7], 2.0 * (e[2] - z * e[8])];
        let mut state = crate::kirchhoff::plane_stress_state(inplane, m);
        let (shear_psi, tau) = energy_gradient(|g| shear_energy(*g, m), [e[3], e[4]]);
        let ezz = e[5];
        state.strain[2] = ezz;
        state.strain[4] = 0.5 * e[3];
        state.strain[5] = 0.5 * e[4];
        state.stress[2] = m.young * ezz;
        state.stress[4] = tau[0];
        state.stress[5] = tau[1];
        state.energy_density += shear_psi + 0.5 * m.young * ezz * ezz;
        Some(state)
    }
}

/// The MITC8 tying distance `a = 1/√3` (thesis Fig. 28a).
pub fn tying_distance() -> f64 {
    1.0 / 3f64.sqrt()
}

/// The six tying points of `γ_xz` (thesis Fig. 28a), in the order of `h¹ … h⁴, 5a, 5b`:
/// `(−a, −1), (a, −1), (a, 1), (−a, 1), (−a, 0), (a, 0)`. Those of `γ_yz` follow by
/// swapping `ξ` and `η`.
pub fn tying_points_xz() -> [[f64; 2]; 6] {
    let a = tying_distance();
    [[-a, -1.0], [a, -1.0], [a, 1.0], [-a, 1.0], [-a, 0.0], [a, 0.0]]
}

/// The interpolation functions `h¹ … h⁵` of `γ_xz` at `(ξ, η)` (eq. 18.57); those of
/// `γ_yz` are `ans_functions_xz(η, ξ)`.
pub fn ans_functions_xz(xi: f64, eta: f64) -> [f64; 5] {
    let a = tying_distance();
    let s = xi / a;
    let h5 = (1.0 - s * s) * (1.0 - eta * eta);
    [
        0.25 * (1.0 - s) * (1.0 - eta) - 0.25 * h5,
        0.25 * (1.0 + s) * (1.0 - eta) - 0.25 * h5,
        0.25 * (1.0 + s) * (1.0 + eta) - 0.25 * h5,
        0.25 * (1.0 - s) * (1.0 + eta) - 0.25 * h5,
        h5,
    ]
}

/// Weights of the six sampled strains `γ¹ … γ⁴, γ^5a, γ^5b` in eq. 18.56.
fn ans_weights(h: [f64; 5]) -> [f64; 6] {
    [h[0], h[1], h[2], h[3], 0.5 * h[4], 0.5 * h[4]]
}

/// The shear tying schemes of the quadratic elements: the same six points per component
/// (thesis Fig. 28a, [`tying_points_xz`]), different interpolations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShearTyingScheme {
    /// MITC8 (eq. 18.56–18.57): bilinear in `(ξ/a, η)` through the four edge points plus
    /// the bubble `h⁵` carried by the two centre-line points.
    Mitc8,
    /// MITC9 (Bucalem and Bathe 1993): `γ_xz` linear in `ξ` through `ξ = ±a` and quadratic
    /// in `η` through `η = −1, 0, 1` (Lagrange interpolation on the 2 × 3 points); `γ_yz` by
    /// symmetry.
    Mitc9,
}

impl ShearTyingScheme {
    /// The scheme of an element with `n` nodes.
    pub fn for_nodes(n: usize) -> Option<Self> {
        match n {
            8 => Some(Self::Mitc8),
            9 => Some(Self::Mitc9),
            _ => None,
        }
    }

    /// Weights of the six tying values of `γ_xz` (order of [`tying_points_xz`]) at
    /// `(ξ, η)`; those of `γ_yz` are `weights(η, ξ)`.
    pub fn weights(&self, xi: f64, eta: f64) -> [f64; 6] {
        match self {
            Self::Mitc8 => ans_weights(ans_functions_xz(xi, eta)),
            Self::Mitc9 => {
                let a = tying_distance();
                let (lm, lp) = (0.5 * (1.0 - xi / a), 0.5 * (1.0 + xi / a));
                let (qm, q0, qp) = (0.5 * eta * (eta - 1.0), 1.0 - eta * eta, 0.5 * eta * (eta + 1.0));
                // (−a,−1), (a,−1), (a,1), (−a,1), (−a,0), (a,0)
                [lm * qm, lp * qm, lp * qp, lm * qp, lm * q0, lp * q0]
            }
        }
    }
}

/// Reference data of the ANS shear density at an integration point.
#[derive(Clone, Debug)]
pub struct AnsPoint {
    /// The reference frame at the integration point.
    pub frame: ShellFrame,
    /// The assumed covariant shear strains of the reference configuration.
    pub gamma0: [f64; 2],
    /// `|R_z|` at the integration point.
    pub rz0: f64,
}

/// Transverse shear energy with the assumed natural strains of the six-point MITC8 scheme
/// (thesis Section 18.2, eq. 18.56–18.57).
///
/// Each assumed strain is one invariant, `γ_xz^ANS = Σ_i w_i(ξ, η) (r_x·r_z)(P_i)`, with
/// the kinematic vectors sampled at the tying points (`Site::Fixed`) and the weights
/// `w = [h¹, h², h³, h⁴, ½h⁵, ½h⁵]` of the integration point as coefficients; the same
/// combination of reference values is subtracted, and the covariant result is mapped to
/// the local frame at the integration point as in [`ShellMidplane`].
#[derive(Clone, Debug)]
pub struct AnsShear {
    /// Isotropic material.
    pub material: Elastic,
    /// Thickness `h`.
    pub thickness: f64,
    /// The tying points and interpolation of the assumed strains (MITC8 or MITC9).
    pub scheme: ShearTyingScheme,
}

impl Density<2> for AnsShear {
    type Point = AnsPoint;

    fn name(&self) -> &'static str {
        "shell-ans-shear"
    }

    /// `r_x, r_z` at the six `γ_xz` points (vectors `0..12`, pairs), `r_y, r_z` at the six
    /// `γ_yz` points (`12..24`), then `r_x, r_y, r_z` at the integration point (`24..27`, for
    /// the reference frame only).
    fn kinematics(&self) -> Vec<KinematicVector> {
        let mut v = Vec::with_capacity(27);
        for p in tying_points_xz() {
            let site = Site::Fixed([p[0], p[1], 0.0]);
            v.push(KinematicVector {
                derivative: [1, 0, 0],
                site,
            });
            v.push(KinematicVector {
                derivative: [0, 0, 1],
                site,
            });
        }
        for p in tying_points_xz() {
            let site = Site::Fixed([p[1], p[0], 0.0]);
            v.push(KinematicVector {
                derivative: [0, 1, 0],
                site,
            });
            v.push(KinematicVector {
                derivative: [0, 0, 1],
                site,
            });
        }
        v.extend_from_slice(&KINEMATICS[..3]);
        v
    }

    fn prepare(&self, xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<AnsPoint>, String> {
        let frame = ShellFrame::new(&g0[24], &g0[25])?;
        let rz0 = g0[26].norm();
        if !(rz0.is_finite() && rz0 > 0.0) {
            return Err("vanishing reference transverse slope r_z".into());
        }
        let wxz = self.scheme.weights(xi[0], xi[1]);
        let wyz = self.scheme.weights(xi[1], xi[0]);
        let terms = |w: [f64; 6], offset: usize| -> Vec<InvariantTerm> {
            (0..6)
                .map(|i| InvariantTerm {
                    coef: w[i],
                    prim: Primitive::Dot(offset + 2 * i, offset + 2 * i + 1),
                })
                .collect()
        };
        let invariants = Invariants {
            terms: vec![terms(wxz, 0), terms(wyz, 12)],
        };
        let mut gamma0 = [0.0; 2];
        invariants.eval(g0, &mut gamma0);
        Ok(Prepared {
            point: AnsPoint { frame, gamma0, rz0 },
            invariants,
        })
    }

    /// Linear elasticity in the strain components: exactly quadratic.
    fn quadratic(&self) -> bool {
        true
    }

    fn density<D: Scalar>(&self, inv: &[D; 2], p: &AnsPoint) -> D {
        let g = p.frame.vector([inv[0] - p.gamma0[0], inv[1] - p.gamma0[1]]);
        let s = 1.0 / p.rz0;
        shear_energy([g[0] * s, g[1] * s], &self.material) * self.thickness
    }
}

/// Locking remedies of thesis Table 3. "Reduced" is one Gauss point per direction fewer
/// than the full rule (2×2 for the quadratic elements, 1×1 for the bilinear one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Remedy {
    /// All of eq. 17.50 with the full rule ("ANCF Unmodified").
    #[default]
    Unmodified,
    /// Membrane term with the reduced rule ("ANCF RI ε_m").
    RiMembrane,
    /// Membrane and transverse shear terms with the reduced rule ("ANCF RI ε_m + γ_t").
    RiMembraneShear,
    /// Membrane with the reduced rule, transverse shear by assumed natural strains
    /// ("ANCF RI ε_m + ANS γ_t"): the MITC8 scheme of eq. 18.56 for the 8-node element, the
    /// MITC9 scheme for the 9-node element ([`ShearTyingScheme`]).
    AnsShear,
    /// Transverse shear by the assumed natural strains of [`Remedy::AnsShear`], every other
    /// part with the full rule: for the 9-node element, whose reduced membrane rule leaves
    /// three spurious membrane modes that communicate between elements.
    AnsShearFull,
}

impl Remedy {
    /// Every remedy, in the order of thesis Table 3.
    pub const ALL: [Remedy; 5] = [
        Remedy::Unmodified,
        Remedy::RiMembrane,
        Remedy::RiMembraneShear,
        Remedy::AnsShear,
        Remedy::AnsShearFull,
    ];

    /// The remedy's name in scenes and on the command line (`"ri-membrane"`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            Remedy::Unmodified => "unmodified",
            Remedy::RiMembrane => "ri-membrane",
            Remedy::RiMembraneShear => "ri-membrane-shear",
            Remedy::AnsShear => "ans-shear",
            Remedy::AnsShearFull => "ans-shear-full",
        }
    }

    /// The remedy of a name ([`Remedy::name`]); the error lists the names.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL.iter().copied().find(|r| r.name() == s).ok_or_else(|| {
            format!(
                "unknown remedy \"{s}\" (available: {})",
                Self::ALL.iter().map(|r| r.name()).collect::<Vec<_>>().join(", ")
            )
        })
    }
}

/// Options of a shear deformable shell element.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellOptions {
    /// The locking remedy of thesis Table 3.
    pub remedy: Remedy,
    /// Assumed natural strain for the thickness strain (the remedy for curvature thickness
    /// locking proposed in thesis Section 19.3, see [`AnsThickness`]): `r_z·r_z` is sampled
    /// at the nodes and interpolated with the element's own shape functions. Combines with
    /// every [`Remedy`]; the thickness term keeps the full rule.
    #[serde(default)]
    pub thickness_ans: bool,
}

impl From<Remedy> for ShellOptions {
    /// The options of a remedy, without the thickness ANS.
    fn from(remedy: Remedy) -> Self {
        Self {
            remedy,
            thickness_ans: false,
        }
    }
}

impl ShellOptions {
    /// The suffix of the element name: the remedy, `+ ans-thickness` if set.
    pub fn name(&self) -> String {
        if self.thickness_ans {
            format!("{} + ans-thickness", self.remedy.name())
        } else {
            self.remedy.name().to_string()
        }
    }
}

/// The in-plane node coordinates `(ξ_n, η_n)` of an interpolation and, for each node, the
/// index of the shape function of its position value `r` (the nodal sampling of the
/// thickness tyings).
pub fn position_dofs<I: Interpolation>() -> Result<(Vec<[f64; 2]>, Vec<usize>), String> {
    let mut nodes = Vec::with_capacity(I::N_NODES);
    let mut dofs = Vec::with_capacity(I::N_NODES);
    for (node, xi) in I::NODES.iter().enumerate() {
        let k = I::DOFS
            .iter()
            .position(|d| d.node == node && d.functional.dx + d.functional.dy + d.functional.dz == 0)
            .ok_or_else(|| format!("{}: node {node} has no position coordinates", I::NAME))?;
        nodes.push([xi[0], xi[1]]);
        dofs.push(k);
    }
    Ok((nodes, dofs))
}

/// Reference data of the thickness ANS density at an integration point.
#[derive(Clone, Debug)]
pub struct AnsThicknessPoint {
    /// `Σ_n N_n(ξ, η) (R_z·R_z)(node n)`, the assumed reference value.
    pub rzz0: f64,
}

/// Thickness energy `h/2 E ε_zz²` (eq. 17.49) with an assumed natural thickness strain
/// (thesis Section 19.3): `r_z·r_z` sampled at the nodes and redistributed with the
/// shape functions of the kinematic description,
///
/// ```text
/// (r_z·r_z)^ANS(ξ, η) = Σ_n N_n(ξ, η) (r_z·r_z)(ξ_n, η_n),
/// ε_zz^ANS = ½ ((r_z·r_z)^ANS − (R_z·R_z)^ANS) / (R_z·R_z)^ANS
/// ```
///
/// with `N_n` the shape functions of the nodal positions at `ζ = 0`: the serendipity
/// functions of eq. 16.48 for the 8-node element, the biquadratic Lagrange functions for
/// the 9-node element and the bilinear ones (Bathe–Dvorkin style sampling at the corners)
/// for the 4-node element. The invariant is one linear combination of the dot products of
/// the nodal transverse slopes (`Site::Fixed` at the nodes), the shape-function values of
/// the integration point its coefficients. When the nodal slopes are unit vectors, as in a
/// curved configuration with radial slopes (Fig. 33–35), `ε_zz^ANS` vanishes identically,
/// where the interpolated `r_z` of eq. 17.53 shortens between the nodes.
#[derive(Clone, Debug)]
pub struct AnsThickness {
    /// Isotropic material.
    pub material: Elastic,
    /// Thickness `h`.
    pub thickness: f64,
    /// The nodes `(ξ_n, η_n)` of the interpolation.
    pub nodes: Vec<[f64; 2]>,
    /// For each node, the shape function of its position value (`r`, order 0).
    pub value_dofs: Vec<usize>,
    /// The shape functions of the interpolation (`shape_derivatives::<I, f64>`).
    pub shape_values: fn([f64; 3], [f64; 3]) -> ShapeDerivatives<f64>,
}

impl AnsThickness {
    /// The density for interpolation `I`.
    pub fn new<I: Interpolation>(material: Elastic, thickness: f64) -> Result<Self, String> {
        let (nodes, value_dofs) = position_dofs::<I>()?;
        Ok(Self {
            material,
            thickness,
            nodes,
            value_dofs,
            shape_values: shape_derivatives::<I, f64>,
        })
    }
}

impl Density<1> for AnsThickness {
    type Point = AnsThicknessPoint;

    fn name(&self) -> &'static str {
        "shell-ans-thickness"
    }

    /// `r_z` at the nodes, in node order.
    fn kinematics(&self) -> Vec<KinematicVector> {
        self.nodes
            .iter()
            .map(|p| KinematicVector {
                derivative: [0, 0, 1],
                site: Site::Fixed([p[0], p[1], 0.0]),
            })
            .collect()
    }

    fn prepare(&self, xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<AnsThicknessPoint>, String> {
        // The values of the position shape functions do not depend on the half extents.
        let n = (self.shape_values)([xi[0], xi[1], 0.0], [1.0; 3]).n;
        let invariants = Invariants {
            terms: vec![self
                .value_dofs
                .iter()
                .enumerate()
                .map(|(node, &k)| InvariantTerm {
                    coef: n[k],
                    prim: Primitive::Dot(node, node),
                })
                .collect()],
        };
        let mut rzz0 = [0.0];
        invariants.eval(g0, &mut rzz0);
        if !(rzz0[0].is_finite() && rzz0[0] > 0.0) {
            return Err(format!(
                "assumed reference r_z·r_z = {:.3e} is not positive (nodal transverse slopes vanish)",
                rzz0[0]
            ));
        }
        Ok(Prepared {
            point: AnsThicknessPoint { rzz0: rzz0[0] },
            invariants,
        })
    }

    /// Linear elasticity in the strain components: exactly quadratic.
    fn quadratic(&self) -> bool {
        true
    }

    fn density<D: Scalar>(&self, inv: &[D; 1], p: &AnsThicknessPoint) -> D {
        let ezz = (inv[0] - p.rzz0) * (0.5 / p.rzz0);
        ezz * ezz * (0.5 * self.material.young * self.thickness)
    }
}

/// The energy of a shell element: the midplane terms a remedy splits eq. 17.49 into (one
/// with everything, or a reduced-rule and a full-rule part), the MITC8 shear term of
/// [`Remedy::AnsShear`] and the thickness ANS term of [`ShellOptions::thickness_ans`].
#[derive(Clone, Debug)]
pub struct ShellModel<I: Interpolation> {
    terms: ShellTerms<I>,
}

/// The terms of a [`ShellModel`]: midplane terms, MITC shear term, thickness ANS term.
type ShellTerms<I> = (
    Vec<Term<I, ShellMidplane, 9>>,
    Option<Term<I, AnsShear, 2>>,
    Option<Term<I, AnsThickness, 1>>,
);

impl<I: Interpolation> ShellModel<I> {
    /// The midplane terms (for inspection in tests).
    pub fn midplane_terms(&self) -> Vec<&Term<I, ShellMidplane, 9>> {
        self.terms.0.iter().collect()
    }

    /// The ANS shear term, if any.
    pub fn ans_term(&self) -> Option<&Term<I, AnsShear, 2>> {
        self.terms.1.as_ref()
    }

    /// The thickness ANS term, if any.
    pub fn ans_thickness_term(&self) -> Option<&Term<I, AnsThickness, 1>> {
        self.terms.2.as_ref()
    }
}

/// The energy of a shell model is the sum of its terms, in order (the
/// [`EnergyModel`](ancf_core::element::EnergyModel) of
/// the composition, [`ancf_core::compose`]).
impl<I: Interpolation> Composite for ShellModel<I> {
    type Parts = ShellTerms<I>;
    fn parts(&self) -> &ShellTerms<I> {
        &self.terms
    }

    /// The strains of the midplane term with the bending part (the full rule, whose points
    /// are reported), with the assumed strains of the remedy terms in place of the
    /// compatible ones: the MITC transverse shear of [`AnsShear`] and the thickness strain of
    /// [`AnsThickness`] (the strains the energy integrates); reduced-rule remedies change
    /// the quadrature, not the strain field.
    fn recover_parts(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        let (midplane, ans_shear, ans_thickness) = &self.terms;
        let term = midplane.iter().find(|t| t.density().parts.bending)?;
        let inplane = inplane_points(&term.rule().points);
        let adjust = |xi: [f64; 3], p: &ShellPoint, args: &mut [f64; 9]| -> Result<(), String> {
            let half = (ctx.half_at)(xi);
            if let Some(a) = ans_shear {
                let (ap, g) = arguments_at::<I, AnsShear, 2>(a.density(), xi, half, ctx.q0, q, &[])?;
                let gamma = ap.frame.vector([g[0] - ap.gamma0[0], g[1] - ap.gamma0[1]]);
                args[3] = p.strain0[3] + gamma[0] / ap.rz0;
                args[4] = p.strain0[4] + gamma[1] / ap.rz0;
            }
            if let Some(t) = ans_thickness {
                let (tp, c) = arguments_at::<I, AnsThickness, 1>(t.density(), xi, half, ctx.q0, q, &[])?;
                args[5] = p.strain0[5] + (c[0] - tp.rzz0) * 0.5 / tp.rzz0;
            }
            Ok(())
        };
        recover_density::<I, ShellMidplane, 9>(term.density(), &inplane, ctx, q, &[], Some(&adjust))
    }
}

/// A shear and thickness deformable shell element.
pub type Shell<I> = AncfElement<I, ShellModel<I>>;

/// Gauss points per direction of the full rule: exact for the element's stiffness on an
/// affine reference (`max in-plane degree + 1`: 2 for the bilinear, 3 for the quadratic
/// elements, thesis Section 19).
pub fn full_rule_points<I: Interpolation>() -> usize {
    let deg = I::MONOMIALS
        .iter()
        .map(|m| m[0].max(m[1]) as usize)
        .max()
        .unwrap_or(1);
    deg + 1
}

/// Build a shell element of interpolation `I` (position and transverse slope fields, e.g.
/// [`crate::Shell8`]) with nominal length `L`, width `W` (the parametric scaling of the
/// slopes), thickness `h` and reference coordinates `q0`.
pub fn shell<I: Interpolation>(
    material: Elastic,
    thickness: f64,
    length: f64,
    width: f64,
    q0: Vec<f64>,
    options: ShellOptions,
) -> Result<Shell<I>, String> {
    material.validate()?;
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(format!("thickness must be positive and finite, got {thickness}"));
    }
    if !I::DOFS.iter().any(|d| d.functional.dz == 1) {
        return Err(format!(
            "{}: a shear deformable shell needs transverse slopes r_z",
            I::NAME
        ));
    }
    let half = [0.5 * length, 0.5 * width, 0.5 * thickness];
    let full = full_rule_points::<I>();
    let reduced = full - 1;
    let rule = |n: usize| {
        let r = gauss_legendre(n);
        CellRule::surface(&r, &r)
    };
    let midplane = |parts| ShellMidplane {
        material,
        thickness,
        parts,
    };
    // With the thickness ANS, the thickness part leaves the midplane terms.
    let full_thickness = !options.thickness_ans;
    let split = |reduced_parts: ShellParts| -> Result<_, String> {
        let full_parts = ShellParts {
            membrane: !reduced_parts.membrane,
            shear: !reduced_parts.shear,
            thickness: full_thickness,
            bending: true,
        };
        Ok(vec![
            Term::new(midplane(reduced_parts), rule(reduced), half, &q0)?,
            Term::new(midplane(full_parts), rule(full), half, &q0)?,
        ])
    };
    let mut ans_shear = None;
    let midplane_terms = match options.remedy {
        Remedy::Unmodified => vec![Term::new(
            midplane(ShellParts {
                thickness: full_thickness,
                ..ShellParts::ALL
            }),
            rule(full),
            half,
            &q0,
        )?],
        Remedy::RiMembrane => split(ShellParts {
            membrane: true,
            ..ShellParts::NONE
        })?,
        Remedy::RiMembraneShear => split(ShellParts {
            membrane: true,
            shear: true,
            ..ShellParts::NONE
        })?,
        Remedy::AnsShear | Remedy::AnsShearFull => {
            let scheme = match ShearTyingScheme::for_nodes(I::N_NODES) {
                Some(s) if full == 3 => s,
                _ => {
                    return Err(format!(
                        "{}: remedy \"ans-shear\" is the MITC8 (8-node, thesis eq. 18.56) or MITC9 (9-node) \
                         scheme of the quadratic elements",
                        I::NAME
                    ))
                }
            };
            let a = Term::new(
                midplane(ShellParts {
                    membrane: true,
                    ..ShellParts::NONE
                }),
                rule(if options.remedy == Remedy::AnsShearFull {
                    full
                } else {
                    reduced
                }),
                half,
                &q0,
            )?;
            let b = Term::new(
                midplane(ShellParts {
                    thickness: full_thickness,
                    bending: true,
                    ..ShellParts::NONE
                }),
                rule(full),
                half,
                &q0,
            )?;
            ans_shear = Some(Term::new(
                AnsShear {
                    material,
                    thickness,
                    scheme,
                },
                rule(full),
                half,
                &q0,
            )?);
            vec![a, b]
        }
    };
    let ans_thickness = if options.thickness_ans {
        Some(Term::new(
            AnsThickness::new::<I>(material, thickness)?,
            rule(full),
            half,
            &q0,
        )?)
    } else {
        None
    };
    let model = ShellModel {
        terms: (midplane_terms, ans_shear, ans_thickness),
    };
    let name = format!("{} midplane {}", I::NAME, options.name());
    Ok(AncfElement::new(name, model, half, q0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn left_handed_transverse_slopes_are_rejected() {
        use crate::interpolations::Shell8;
        use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
        let quad = BilinearQuad::rectangle(1.0, 1.0, 0.1);
        let half = [0.5, 0.5, 0.05];
        let material = Elastic::new(2.1e11, 0.3, 0.0).unwrap();
        let q0 = nodal_coordinates::<Shell8, _>(&quad, half);
        assert!(shell::<Shell8>(material, 0.1, 1.0, 1.0, q0.clone(), ShellOptions::default()).is_ok());
        // Flip every r_z: the reference is now left-handed.
        let mut flipped = q0;
        for (k, d) in Shell8::DOFS.iter().enumerate() {
            if d.functional.dz == 1 {
                for a in 0..3 {
                    flipped[3 * k + a] = -flipped[3 * k + a];
                }
            }
        }
        let err = shell::<Shell8>(material, 0.1, 1.0, 1.0, flipped, ShellOptions::default()).unwrap_err();
        assert!(err.contains("left-handed"), "{err}");
    }

    #[test]
    fn ans_functions_interpolate_the_tying_points() {
        let pts = tying_points_xz();
        // h¹ … h⁴ are one at their point and zero at the others and at the centre.
        for (i, p) in pts[..4].iter().enumerate() {
            let h = ans_functions_xz(p[0], p[1]);
            for (j, hj) in h.iter().enumerate() {
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!((hj - expect).abs() < 1e-14, "h{} at point {}: {hj}", j + 1, i + 1);
            }
        }
        let h = ans_functions_xz(0.0, 0.0);
        assert!(h[..4].iter().all(|x| x.abs() < 1e-15) && (h[4] - 1.0).abs() < 1e-15);
        // Partition of unity: a constant strain is reproduced everywhere.
        for (xi, eta) in [(0.3, -0.7), (-0.9, 0.2), (0.77, 0.77)] {
            let w = ans_weights(ans_functions_xz(xi, eta));
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn mitc9_weights_interpolate_the_tying_points_and_reproduce_their_space() {
        let pts = tying_points_xz();
        let s = ShearTyingScheme::Mitc9;
        for (i, p) in pts.iter().enumerate() {
            let w = s.weights(p[0], p[1]);
            for (j, wj) in w.iter().enumerate() {
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!((wj - expect).abs() < 1e-14, "w{j} at point {i}: {wj}");
            }
        }
        // Every field a(ξ) b(η) with a linear and b quadratic is reproduced.
        let f = |x: f64, y: f64| (0.3 + 1.7 * x) * (0.5 - 0.2 * y + 0.9 * y * y);
        for (xi, eta) in [(0.3, -0.7), (-0.9, 0.2), (0.77, 0.77), (1.0, -1.0)] {
            let w = s.weights(xi, eta);
            let interp: f64 = w.iter().zip(&pts).map(|(wk, p)| wk * f(p[0], p[1])).sum();
            assert!((interp - f(xi, eta)).abs() < 1e-13, "{interp} vs {}", f(xi, eta));
        }
    }

    #[test]
    fn shell_frame_maps_covariant_vectors() {
        // A skew frame: the covariant components of a Cartesian vector v are J v.
        let a1 = Vector3::new(2.0, 0.0, 0.0);
        let a2 = Vector3::new(0.5, 1.5, 0.0);
        let f = ShellFrame::new(&a1, &a2).unwrap();
        let v = Vector3::new(0.3, -0.8, 0.0);
        let cov = [a1.dot(&v), a2.dot(&v)];
        let cart = f.vector(cov);
        assert!((cart[0] - v.dot(&f.surface.e1)).abs() < 1e-14);
        assert!((cart[1] - v.dot(&f.surface.e2)).abs() < 1e-14);
    }
}
