//! Kirchhoff plate energy of the thin gradient-deficient elements (thesis eq. 6.18–6.21).
//!
//! ```text
//! W = h/2 ∫ εᵀ D_m ε dA + 1/2 ∫ κᵀ D_κ κ dA,     D_κ = h³/12 D_m          (6.18, 6.19)
//! ```
//!
//! with, relative to the reference configuration and in the local orthonormal frame of the
//! reference midsurface (see [`ancf_core::frame`]),
//!
//! * membrane strain `ε = [E₁₁, E₂₂, 2E₁₂]` of `E_αβ = ½ (r_α·r_β − R_α·R_β)` (eq. 6.20);
//! * curvature change `κ = [K₁₁, K₂₂, 2K₁₂]` of `K_αβ = b_αβ − B_αβ`, where eq. 6.21 gives
//!   `b_αβ = r_αβ · n / |n|³`, `n = r_x × r_y`. Applied in the local orthonormal frame
//!   (whose area stretch is `|n₀|`) this reads `b_αβ = (r_αβ · n) |n₀|² / |n|³`, which is
//!   eq. 6.21 exactly for rectangular elements (`|n₀| = 1`). [`CurvatureMeasure::UnitNormal`]
//!   selects the second fundamental form `b_αβ = r_αβ · n/|n|` instead; the two differ by the
//!   membrane stretch `|n₀|²/|n|²` (the thesis's open question on curvature measures).
//!
//! Invariants (see [`ancf_core::invariant`]): `r_x·r_x, r_y·r_y, r_x·r_y` and the triple
//! products `r_αβ · (r_x × r_y)`.

use ancf_core::density::{Density, KinematicVector, Prepared};
use ancf_core::frame::SurfaceFrame;
use ancf_core::invariant::{Invariants, Primitive};
use ancf_core::material::Elastic;
use ancf_core::nalgebra::Vector3;
use ancf_core::scalar::Scalar;
use ancf_core::stress::{energy_gradient, LocalState};
use serde::{Deserialize, Serialize};

/// How the curvature of the midsurface is measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CurvatureMeasure {
    /// `r_αβ · n / |n|³` (thesis eq. 6.21, Dmitrochenko–Pogorelov, Dufva–Shabana).
    #[default]
    Thesis,
    /// `r_αβ · n / |n|`, the second fundamental form.
    UnitNormal,
}

/// Which parts of eq. 6.18 a density integrates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Parts {
    /// The membrane energy `h/2 ∫ εᵀ D_m ε dA` (eq. 6.18, first term).
    pub membrane: bool,
    /// The bending energy `1/2 ∫ κᵀ D_κ κ dA` (eq. 6.18, second term).
    pub bending: bool,
}

/// Reference data of the Kirchhoff density at an integration point.
#[derive(Clone, Debug)]
pub struct KirchhoffPoint {
    /// The local orthonormal frame of the reference midsurface.
    pub frame: SurfaceFrame,
    /// Reference metric `[R₁·R₁, R₂·R₂, R₁·R₂]`.
    pub metric0: [f64; 3],
    /// Reference curvature `[B₁₁, B₂₂, B₁₂]`.
    pub curvature0: [f64; 3],
    /// `|n₀|²`.
    pub area0_sq: f64,
}

/// The Kirchhoff plate density (membrane and/or bending), eq. 6.18.
#[derive(Clone, Debug)]
pub struct Kirchhoff {
    /// Isotropic material (`D_m`, plane stress).
    pub material: Elastic,
    /// Thickness `h`.
    pub thickness: f64,
    /// The curvature measure `b_αβ` (eq. 6.21 or the second fundamental form).
    pub curvature: CurvatureMeasure,
    /// Which parts of eq. 6.18 the density integrates.
    pub parts: Parts,
}

/// Kinematic vectors: `r_x, r_y, r_xx, r_yy, r_xy`.
const KINEMATICS: [KinematicVector; 5] = [
    KinematicVector::at_point([1, 0, 0]),
    KinematicVector::at_point([0, 1, 0]),
    KinematicVector::at_point([2, 0, 0]),
    KinematicVector::at_point([0, 2, 0]),
    KinematicVector::at_point([1, 1, 0]),
];

/// Metric invariants `r_x·r_x, r_y·r_y, r_x·r_y`.
const METRIC: [Primitive; 3] = [Primitive::Dot(0, 0), Primitive::Dot(1, 1), Primitive::Dot(0, 1)];

/// Membrane strain `ε = [E₁₁, E₂₂, 2E₁₂]` (Cartesian, Voigt) from the metric (eq. 6.20).
#[inline]
pub fn membrane_strain<D: Scalar>(metric: [D; 3], p: &KirchhoffPoint) -> [D; 3] {
    let e = p.frame.cartesian([
        (metric[0] - p.metric0[0]) * 0.5,
        (metric[1] - p.metric0[1]) * 0.5,
        (metric[2] - p.metric0[2]) * 0.5,
    ]);
    [e[0], e[1], e[2] * 2.0]
}

/// Curvature change `κ = [K₁₁, K₂₂, 2K₁₂]` (Cartesian, Voigt) from the metric and the
/// triple products `r_αβ · n` (eq. 6.21).
#[inline]
pub fn curvature_change<D: Scalar>(
    metric: [D; 3],
    triple: [D; 3],
    measure: CurvatureMeasure,
    p: &KirchhoffPoint,
) -> [D; 3] {
    let n_sq = metric[0] * metric[1] - metric[2] * metric[2];
    let factor = match measure {
        CurvatureMeasure::Thesis => n_sq.powf(-1.5) * p.area0_sq,
        CurvatureMeasure::UnitNormal => n_sq.powf(-0.5),
    };
    let k = p.frame.cartesian([
        triple[0] * factor - p.curvature0[0],
        triple[1] * factor - p.curvature0[1],
        triple[2] * factor - p.curvature0[2],
    ]);
    [k[0], k[1], k[2] * 2.0]
}

/// `½ vᵀ D_m v` for the plane-stress matrix `D_m` of eq. 6.19 (Voigt `v = [v₁, v₂, γ]`).
#[inline]
pub fn plane_stress_energy<D: Scalar>(v: [D; 3], m: &Elastic) -> D {
    let nu = m.poisson;
    (v[0] * v[0] + v[1] * v[1] + v[0] * v[1] * (2.0 * nu) + v[2] * v[2] * (0.5 * (1.0 - nu)))
        * (0.5 * m.plane_stress_modulus())
}

/// The state of plane stress at the in-plane strain `e = [E₁₁, E₂₂, 2E₁₂]`: `S = ∂W/∂e` of
/// [`plane_stress_energy`] by AD, `E₃₃ = −ν/(1−ν) (E₁₁ + E₂₂)` (`S₃₃ = 0`), no transverse
/// shear.
pub fn plane_stress_state(e: [f64; 3], m: &Elastic) -> LocalState {
    let (psi, s) = energy_gradient(|a| plane_stress_energy(*a, m), e);
    let nu = m.poisson;
    LocalState {
        strain: [e[0], e[1], -nu / (1.0 - nu) * (e[0] + e[1]), 0.5 * e[2], 0.0, 0.0],
        stress: [s[0], s[1], 0.0, s[2], 0.0, 0.0],
        energy_density: psi,
        layer: 0,
    }
}

impl Kirchhoff {
    fn prepare_point(&self, g0: &[Vector3<f64>]) -> Result<KirchhoffPoint, String> {
        let frame = SurfaceFrame::new(&g0[0], &g0[1])?;
        let n0 = g0[0].cross(&g0[1]);
        let area0_sq = n0.norm_squared();
        let metric0 = [g0[0].dot(&g0[0]), g0[1].dot(&g0[1]), g0[0].dot(&g0[1])];
        // Reference curvature b₀ with the chosen measure, so that K = b − b₀ vanishes in the
        // reference configuration (only the bending density has the r_αβ vectors).
        let curvature0 = if g0.len() == 5 {
            let factor = match self.curvature {
                CurvatureMeasure::Thesis => area0_sq.powf(-1.5) * area0_sq,
                CurvatureMeasure::UnitNormal => area0_sq.powf(-0.5),
            };
            [
                g0[2].dot(&n0) * factor,
                g0[3].dot(&n0) * factor,
                g0[4].dot(&n0) * factor,
            ]
        } else {
            [0.0; 3]
        };
        let p = KirchhoffPoint {
            frame,
            metric0,
            curvature0,
            area0_sq,
        };
        Ok(p)
    }
}

impl Density<6> for Kirchhoff {
    type Point = KirchhoffPoint;

    fn name(&self) -> &'static str {
        match (self.parts.membrane, self.parts.bending) {
            (true, true) => "kirchhoff",
            (false, true) => "kirchhoff-bending",
            _ => "kirchhoff-membrane",
        }
    }

    fn kinematics(&self) -> Vec<KinematicVector> {
        KINEMATICS.to_vec()
    }

    fn prepare(&self, _xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<KirchhoffPoint>, String> {
        let point = self.prepare_point(g0)?;
        let invariants = Invariants::simple(&[
            METRIC[0],
            METRIC[1],
            METRIC[2],
            Primitive::Triple(2, 0, 1),
            Primitive::Triple(3, 0, 1),
            Primitive::Triple(4, 0, 1),
        ]);
        Ok(Prepared { point, invariants })
    }

    fn density<D: Scalar>(&self, inv: &[D; 6], p: &KirchhoffPoint) -> D {
        let metric = [inv[0], inv[1], inv[2]];
        let h = self.thickness;
        let mut psi = D::zero();
        if self.parts.membrane {
            psi += plane_stress_energy(membrane_strain(metric, p), &self.material) * h;
        }
        if self.parts.bending {
            let kappa = curvature_change(metric, [inv[3], inv[4], inv[5]], self.curvature, p);
            psi += plane_stress_energy(kappa, &self.material) * (h * h * h / 12.0);
        }
        psi
    }

    /// The Kirchhoff strain at `z = ζ h/2`, `E_αβ(z) = ε_αβ − z κ_αβ` (eq. 6.20–6.21; both
    /// parts whatever [`Parts`] the term integrates), the plane-stress stress `S = ∂W/∂E`
    /// of the energy density `W` of eq. 6.18–6.19 by AD, `S₃₃ = S_α3 = 0`, and the thickness
    /// strain of plane stress `E₃₃ = −ν/(1−ν) (E₁₁ + E₂₂)`.
    fn local_state(&self, inv: &[f64; 6], p: &KirchhoffPoint, zeta: f64) -> Option<LocalState> {
        let metric = [inv[0], inv[1], inv[2]];
        let eps = membrane_strain(metric, p);
        let kappa = curvature_change(metric, [inv[3], inv[4], inv[5]], self.curvature, p);
        let z = 0.5 * zeta * self.thickness;
        let e: [f64; 3] = std::array::from_fn(|k| eps[k] - z * kappa[k]);
        Some(plane_stress_state(e, &self.material))
    }
}

/// The membrane part alone, over the three metric invariants (for a membrane rule that
/// differs from the bending rule).
#[derive(Clone, Debug)]
pub struct KirchhoffMembrane {
    /// Isotropic material (`D_m`, plane stress).
    pub material: Elastic,
    /// Thickness `h`.
    pub thickness: f64,
}

impl Density<3> for KirchhoffMembrane {
    type Point = KirchhoffPoint;

    fn name(&self) -> &'static str {
        "kirchhoff-membrane"
    }

    fn kinematics(&self) -> Vec<KinematicVector> {
        KINEMATICS[..2].to_vec()
    }

    fn prepare(&self, _xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<KirchhoffPoint>, String> {
        let k = Kirchhoff {
            material: self.material,
            thickness: self.thickness,
            curvature: CurvatureMeasure::Thesis,
            parts: Parts {
                membrane: true,
                bending: false,
            },
        };
        Ok(Prepared {
            point: k.prepare_point(g0)?,
            invariants: Invariants::simple(&METRIC),
        })
    }

    /// Linear elasticity in the strain components: exactly quadratic.
    fn quadratic(&self) -> bool {
        true
    }

    fn density<D: Scalar>(&self, inv: &[D; 3], p: &KirchhoffPoint) -> D {
        plane_stress_energy(membrane_strain([inv[0], inv[1], inv[2]], p), &self.material) * self.thickness
    }
}
