//! The continuum-mechanics energy of ANCF shells: the Green–Lagrange strain of the full
//! three-dimensional position field, a Saint Venant–Kirchhoff material and quadrature
//! through the thickness (thesis Section 17 contrasts it with the elastic midplane energy;
//! the peer elements of Project Chrono, `ChElementShellANCF_3423/3443/3833`, use it).
//!
//! At a volume point `(ξ, η, ζ)` the covariant metric `C_ab = r_a · r_b` (`a, b ∈ x, y, z`,
//! derivatives of `r(x, y, z)` with respect to the element's physical parameter
//! coordinates) gives the covariant Green–Lagrange strain `½ (C − C₀)`; with the reference
//! gradient `J₀ = [R_x R_y R_z]` and a local orthonormal frame `R = [e₁ e₂ e₃]` of the
//! reference layer (`e₃` the normal, [`SurfaceFrame`]), the strain in the local frame is
//!
//! ```text
//! E = Aᵀ ½ (C − C₀) A,   A = J₀⁻¹ R          (E = ½ (FᵀF − I) with F = J J₀⁻¹)
//! ```
//!
//! The six invariants are the dot products `C_xx, C_yy, C_zz, C_xy, C_xz, C_yz` (with the
//! tyings of the ANS options); the map `T` to the local strain is the density's
//! [`Density::linear_map`], so the density is a function of the six local strain components
//! and the enhanced strains add to them directly. Rigid motions leave the invariants
//! unchanged and the reference is strain-free by construction.
//!
//! Materials ([`ContinuumLaw`]): Saint Venant–Kirchhoff, `ψ = ½ λ (tr E)² + μ E : E`, or the
//! *decoupled* law of the elastic midplane approach (plane stress for `E₁₁, E₂₂, E₁₂`,
//! `G κ` for the transverse shears, `E` for `E₃₃`), which avoids Poisson thickness locking
//! without any enhancement (thesis Section 18.3, last paragraph).
//!
//! Locking remedies, all options of one density:
//! * **ANS transverse shear** ([`ContinuumOptions::ans_shear`]): `C_xz, C_yz` tied at the
//!   edge midpoints (Dvorkin–Bathe, 4-node) or the six points of thesis Fig. 28a with the
//!   MITC8 (eq. 18.56, 8-node) or MITC9 (9-node) interpolation, in the layer `ζ` of the
//!   integration point (`Site::Layer`);
//! * **ANS thickness strain** ([`ContinuumOptions::thickness_ans`]): `C_zz` sampled at the
//!   nodes and interpolated with the element's shape functions (4-node: corner tying as in
//!   Chrono's 3423; 8/9-node: thesis Section 19.3);
//! * **EAS** ([`EasSpace`]): enhanced strains `G α` added to `E` (eq. 18.58–18.59) with
//!   `G = s T₀ M̂(ξ)`, `T₀` the covariant-to-local map at the element centre. For the modes
//!   even in `ζ` (the in-plane modes), `s = det J₀(0)/det J₀(ξ)` (Simo–Rifai), so that the
//!   patch condition eq. 18.60, `∫ G dV = det J₀(0) T₀ ∫ M̂ dξ = 0`, reduces to
//!   `∫ M̂ dξ = 0` — checked for every space when an element is built. For the modes odd in
//!   `ζ` (the thickness modes `ζ p(ξ, η)`), `s = det J₀(ξ, η, 0)/det J₀(ξ)`: the patch
//!   condition holds as well, `∫ G dV = T₀ ∫ det J₀(ξ, η, 0) p dξ dη · ∫ ζ dζ = 0`, on any
//!   geometry, and on a flat element of constant thickness `s = 1`, so the enhanced `E₃₃ = ζ α`
//!   is the same at every in-plane point. With the centre factor instead (Yamashita et al.
//!   2015, Chrono's 3423), `E₃₃` varies with `det J₀` across a distorted element and the
//!   Poisson thickness strain of pure bending, linear in `ζ` and constant in-plane, is not
//!   represented: the distorted bending patch fails (by 3.6e-3 in `docs/benchmarks/patch-tests.md`
//!   before this choice). The parameters are condensed on the element ([`ancf_core::eas`]).

use crate::shell::{position_dofs, tying_points_xz, ShearTyingScheme, SHEAR_CORRECTION};
use ancf_core::density::{Density, KinematicVector, Measure, Prepared, Site};
use ancf_core::eas::EasTerm;
use ancf_core::element::{AncfElement, Element};
use ancf_core::frame::SurfaceFrame;
use ancf_core::interpolation::{shape_derivatives, Interpolation};
use ancf_core::invariant::{InvariantTerm, Invariants, Primitive};
use ancf_core::laminate::Section;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{Matrix3, Vector3};
use ancf_core::quadrature::{gauss_legendre, CellRule};
use ancf_core::scalar::Scalar;
use ancf_core::stress::{energy_gradient, stress_of_tensor_gradient, LocalState};
use ancf_core::term::{as_vectors, Term};
use serde::{Deserialize, Serialize};

/// The material law of the continuum energy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContinuumLaw {
    /// Saint Venant–Kirchhoff: `ψ = ½ λ (tr E)² + μ E : E`.
    #[default]
    Svk,
    /// Plane stress in the layer, `½ G κ γ²` (κ = 5/6) for the transverse shears and
    /// `½ E E₃₃²` for the thickness strain: the decoupling of the elastic midplane energy
    /// (eq. 17.49) applied point by point through the thickness.
    Decoupled,
}

/// The material of a continuum shell: one isotropic layer, or a layered section of
/// orthotropic layers ([`ancf_core::laminate`]), each integrated with its own Gauss rule
/// through its thickness.
#[derive(Clone, Debug, PartialEq)]
pub enum ContinuumMaterial {
    /// One isotropic layer through the whole thickness.
    Isotropic(Elastic),
    /// Orthotropic layers from the bottom (`ζ = −1`) to the top (`ζ = 1`); the layer
    /// thicknesses are fractions of the element's thickness (`t_k / Σ t`).
    Layered(Section),
}

impl From<Elastic> for ContinuumMaterial {
    fn from(m: Elastic) -> Self {
        Self::Isotropic(m)
    }
}

impl From<Section> for ContinuumMaterial {
    fn from(s: Section) -> Self {
        Self::Layered(s)
    }
}

impl From<&Section> for ContinuumMaterial {
    fn from(s: &Section) -> Self {
        Self::Layered(s.clone())
    }
}

impl ContinuumMaterial {
    /// The layer interfaces in `ζ` (`[−1, 1]` for one isotropic layer).
    pub fn interfaces(&self) -> Vec<f64> {
        match self {
            Self::Isotropic(_) => vec![-1.0, 1.0],
            Self::Layered(s) => s.interfaces(),
        }
    }
}

/// One mode of an enhanced-strain space: `factor · ξ^a η^b ζ^c` in the local strain
/// component `component` (`[E₁₁, E₂₂, E₃₃, E₁₂, E₁₃, E₂₃]`, the module's Voigt order).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EasMode {
    /// Index of the local strain component.
    pub component: usize,
    /// Exponents `[a, b, c]` of `ξ^a η^b ζ^c`.
    pub powers: [u8; 3],
    /// Constant factor (½ for a shear strain `2E₁₂` mode written on `E₁₂`).
    pub factor: f64,
}

const fn mode(component: usize, powers: [u8; 3], factor: f64) -> EasMode {
    EasMode {
        component,
        powers,
        factor,
    }
}

const E11: usize = 0;
const E22: usize = 1;
const E33: usize = 2;
const E12: usize = 3;

/// A space of enhanced assumed strains (thesis eq. 18.58–18.59): the natural-coordinate
/// interpolation `M̂(ξ)` as a list of monomial modes, declared as data so that any crate can
/// add one (register it with [`crate::registry::Registry::register_eas`] to use it by name).
/// Every space must satisfy the patch condition eq. 18.60, `∫ M̂ dξ = 0`, which is checked
/// when an element is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EasSpace {
    /// Name in scene files (`eas = "…"`).
    pub name: &'static str,
    /// One line: what the space is and its source.
    pub description: &'static str,
    /// The modes, one per enhanced parameter `α_j`.
    pub modes: &'static [EasMode],
}

impl Default for EasSpace {
    fn default() -> Self {
        Self::NONE
    }
}

impl EasSpace {
    /// No enhancement.
    pub const NONE: Self = Self {
        name: "none",
        description: "no enhanced strains",
        modes: &[],
    };
    /// `E₃₃ = ζ α` (1 parameter): a linear thickness strain through the thickness, the
    /// minimal cure of Poisson thickness locking for fields linear in `ζ`.
    pub const THICKNESS_LINEAR: Self = Self {
        name: "thickness-linear",
        description: "E33 = zeta alpha (1 parameter): the minimal cure of Poisson thickness locking",
        modes: &[mode(E33, [0, 0, 1], 1.0)],
    };
    /// The 5-parameter space of Yamashita et al. (2015) used by Chrono's 3423 element:
    /// `E₁₁: ξ`, `E₂₂: η`, `2E₁₂: ξ, η` (the in-plane modes of Andelfinger and Ramm 1993)
    /// and `E₃₃: ζ`.
    pub const YAMASHITA5: Self = Self {
        name: "yamashita5",
        description: "E11: xi, E22: eta, 2E12: xi, eta, E33: zeta (5 parameters; Yamashita et al. 2015, \
                      Chrono's 3423)",
        modes: &[
            mode(E11, [1, 0, 0], 1.0),
            mode(E22, [0, 1, 0], 1.0),
            mode(E12, [1, 0, 0], 0.5),
            mode(E12, [0, 1, 0], 0.5),
            mode(E33, [0, 0, 1], 1.0),
        ],
    };
    /// `E₃₃ = ζ (α₁ + α₂ ξ + α₃ η + α₄ ξη + α₅ ξ² + α₆ η² + α₇ ξ²η + α₈ ξη² + α₉ ξ²η²)`:
    /// the 9-parameter thickness enhancement of quadratic solid shells (thesis eq. 18.65,
    /// reference \[32\]; the polynomial missing from the thesis text is the biquadratic
    /// Lagrange space times ζ, after Hauptmann and Schweizerhof's 9-node solid shell).
    pub const SOLID_SHELL9: Self = Self {
        name: "solid-shell9",
        description: "E33 = zeta times the biquadratic Lagrange space (9 parameters; thesis eq. 18.65, \
                      Hauptmann and Schweizerhof)",
        modes: &[
            mode(E33, [0, 0, 1], 1.0),
            mode(E33, [1, 0, 1], 1.0),
            mode(E33, [0, 1, 1], 1.0),
            mode(E33, [1, 1, 1], 1.0),
            mode(E33, [2, 0, 1], 1.0),
            mode(E33, [0, 2, 1], 1.0),
            mode(E33, [2, 1, 1], 1.0),
            mode(E33, [1, 2, 1], 1.0),
            mode(E33, [2, 2, 1], 1.0),
        ],
    };
    /// The spaces this crate declares.
    pub const STANDARD: [Self; 4] = [
        Self::NONE,
        Self::THICKNESS_LINEAR,
        Self::YAMASHITA5,
        Self::SOLID_SHELL9,
    ];

    /// The number of enhanced parameters.
    pub fn len(&self) -> usize {
        self.modes.len()
    }

    /// Whether the space is empty (no enhancement).
    pub fn is_empty(&self) -> bool {
        self.modes.is_empty()
    }

    /// `M̂(ξ)`: one local strain tensor (Voigt order of the module) per parameter.
    pub fn basis(&self, xi: [f64; 3]) -> Vec<[f64; 6]> {
        self.modes
            .iter()
            .map(|m| {
                let p = m.powers;
                let mut col = [0.0; 6];
                col[m.component] =
                    m.factor * xi[0].powi(p[0] as i32) * xi[1].powi(p[1] as i32) * xi[2].powi(p[2] as i32);
                col
            })
            .collect()
    }

    /// `max |∫ M̂ dξ dη dζ|` over the reference cube (exact Gauss rule): the patch-test
    /// condition eq. 18.60 requires zero.
    pub fn patch_condition_residual(&self) -> f64 {
        let r = gauss_legendre(3);
        let rule = CellRule::volume(&r, &r, &r);
        let mut acc = vec![[0.0; 6]; self.len()];
        for (&x, &w) in rule.points.iter().zip(&rule.weights) {
            for (a, col) in acc.iter_mut().zip(self.basis(x)) {
                for k in 0..6 {
                    a[k] += w * col[k];
                }
            }
        }
        acc.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
    }
}

/// Options of the continuum energy.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContinuumOptions {
    /// The material law.
    pub law: ContinuumLaw,
    /// Assumed natural transverse shear strains (Dvorkin–Bathe for 4-node, MITC8 for
    /// 8-node, MITC9 for 9-node elements).
    pub ans_shear: bool,
    /// Assumed natural thickness strain sampled at the nodes.
    pub thickness_ans: bool,
    /// The enhanced-strain space.
    pub eas: EasSpace,
    /// Gauss points per direction `(ξ, η, ζ)`; default: full in-plane (nodes per side, 4
    /// for the quartic fully parameterized element), 2 through the thickness.
    pub rule: Option<[usize; 3]>,
}

impl ContinuumOptions {
    /// Options with the default rule.
    pub const fn new(law: ContinuumLaw, ans_shear: bool, thickness_ans: bool, eas: EasSpace) -> Self {
        Self {
            law,
            ans_shear,
            thickness_ans,
            eas,
            rule: None,
        }
    }

    /// A label of the options, e.g. `continuum svk + ans-shear + eas-yamashita5`.
    pub fn name(&self) -> String {
        let mut s = format!(
            "continuum {}",
            match self.law {
                ContinuumLaw::Svk => "svk",
                ContinuumLaw::Decoupled => "decoupled",
            }
        );
        if self.ans_shear {
            s += " + ans-shear";
        }
        if self.thickness_ans {
            s += " + ans-thickness";
        }
        if !self.eas.is_empty() {
            s += &format!(" + eas-{}", self.eas.name);
        }
        s
    }
}

/// The tying of the transverse shear strains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ShearTying {
    None,
    /// `C_xz` at `(0, ∓1)`, `C_yz` at `(∓1, 0)`, linear in between.
    DvorkinBathe,
    /// Six points per component (thesis Fig. 28a) with the MITC8 (eq. 18.56–18.57) or
    /// MITC9 interpolation.
    Quadratic(ShearTyingScheme),
}

/// Reference data of the continuum density at a point.
#[derive(Clone, Debug)]
pub struct ContinuumPoint {
    /// The linear map of the metric `C = [C_xx, C_yy, C_zz, C_xy, C_xz, C_yz]` (the
    /// invariants) to the local strain: `E = T C − T C₀` ([`Density::linear_map`]).
    pub t: [[f64; 6]; 6],
    /// `T C₀`.
    pub c0: [f64; 6],
    /// The enhanced strains `G_j` (local tensor components), row-major `A × 6`.
    pub enhancement: Vec<f64>,
    /// The layer of the point (index into the section's layers; 0 for one isotropic layer).
    pub layer: usize,
}

/// The layers of a section as the density sees them.
#[derive(Clone, Debug)]
struct LayerStiffness {
    /// The interfaces `ζ_k`, from −1 to 1.
    interfaces: Vec<f64>,
    /// `C_local` of each layer.
    stiffness: Vec<[[f64; 6]; 6]>,
}

/// The continuum density (six invariants; enhanced parameters by [`EasSpace`]).
#[derive(Clone, Debug)]
pub struct Continuum {
    /// The material: one isotropic layer or a layered orthotropic section.
    pub material: ContinuumMaterial,
    /// Layered sections: the interfaces `ζ_k` of the layers and the local stiffness
    /// `C_local` of each (Voigt order of the module, engineering shears; the 3-D matrix for
    /// the Saint Venant–Kirchhoff law, the decoupled one for the decoupled law).
    layers: Option<LayerStiffness>,
    /// The material law (Saint Venant–Kirchhoff, or the decoupled layer law of eq. 17.49).
    pub law: ContinuumLaw,
    /// The enhanced-strain space (`A` enhanced parameters, thesis eq. 18.58–18.59).
    pub eas: EasSpace,
    shear: ShearTying,
    /// Nodes `(ξ, η)` and the shape function of each node's position (thickness tying).
    thickness_nodes: Option<(Vec<[f64; 2]>, Vec<usize>)>,
    shape_values: fn([f64; 3], [f64; 3]) -> ancf_core::interpolation::ShapeDerivatives<f64>,
    /// `T₀`, `det J₀` and the local frame `R₀ = [e₁ e₂ e₃]` at the element centre (EAS only).
    centre: Option<([[f64; 6]; 6], f64, Matrix3<f64>)>,
    /// The reference nodal vectors and half extents, for `det J₀` on the midsurface below
    /// each point (EAS modes odd in `ζ`; empty without EAS).
    reference: (Vec<Vector3<f64>>, [f64; 3]),
}

/// `T` with `E_local = T (C − C₀)` for `A = J₀⁻¹ R`: `E_ij = Σ_ab A_ai A_bj ½ ΔC_ab`.
fn strain_map(a: &Matrix3<f64>) -> [[f64; 6]; 6] {
    // invariant order (a, b) and local order (i, j)
    const IDX: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
    let mut t = [[0.0; 6]; 6];
    for (r, &(i, j)) in IDX.iter().enumerate() {
        for (c, &(p, q)) in IDX.iter().enumerate() {
            // ½ ΔC_pq appears at (p, q) and, off the diagonal, at (q, p).
            let v = if p == q {
                a[(p, i)] * a[(q, j)]
            } else {
                a[(p, i)] * a[(q, j)] + a[(q, i)] * a[(p, j)]
            };
            t[r][c] = 0.5 * v;
        }
    }
    t
}

/// `A = J₀⁻¹ R`, `det J₀` and the local frame `R` from the reference gradient at a point.
fn local_map(g0: &[Vector3<f64>]) -> Result<(Matrix3<f64>, f64, Matrix3<f64>), String> {
    let frame = SurfaceFrame::new(&g0[0], &g0[1])?;
    let j0 = Matrix3::from_columns(&[g0[0], g0[1], g0[2]]);
    let det = j0.determinant();
    let r = Matrix3::from_columns(&[frame.e1, frame.e2, frame.e3]);
    let inv = j0
        .try_inverse()
        .ok_or_else(|| format!("singular reference gradient (det J₀ = {det:.3e})"))?;
    Ok((inv * r, det, r))
}

/// A symmetric tensor `[T₁₁, T₂₂, T₃₃, T₁₂, T₁₃, T₂₃]` in the frame `R_from` expressed in the
/// frame `R_to`: `Qᵀ T Q` with `Q = R_fromᵀ R_to`.
fn rotate_tensor(t: [f64; 6], r_from: &Matrix3<f64>, r_to: &Matrix3<f64>) -> [f64; 6] {
    let m = Matrix3::new(t[0], t[3], t[4], t[3], t[1], t[5], t[4], t[5], t[2]);
    let q = r_from.transpose() * r_to;
    let r = q.transpose() * m * q;
    [r[(0, 0)], r[(1, 1)], r[(2, 2)], r[(0, 1)], r[(0, 2)], r[(1, 2)]]
}

impl Continuum {
    /// The density for interpolation `I` on the reference coordinates `q0`.
    pub fn new<I: Interpolation>(
        material: impl Into<ContinuumMaterial>,
        options: &ContinuumOptions,
        half: [f64; 3],
        q0: &[f64],
    ) -> Result<Self, String> {
        let material = material.into();
        let layers = match &material {
            ContinuumMaterial::Isotropic(m) => {
                m.validate()?;
                None
            }
            ContinuumMaterial::Layered(section) => {
                let section = Section::new(section.layers.clone())?;
                let stiffness = match options.law {
                    ContinuumLaw::Svk => section.local_stiffness(|m| m.stiffness()),
                    ContinuumLaw::Decoupled => {
                        section.local_stiffness(|m| m.decoupled_stiffness(SHEAR_CORRECTION))
                    }
                };
                Some(LayerStiffness {
                    interfaces: section.interfaces(),
                    stiffness,
                })
            }
        };
        let n_alpha = options.eas.len();
        let residual = options.eas.patch_condition_residual();
        if residual > 1e-14 {
            return Err(format!(
                "EAS space {} violates the patch-test condition ∫ M̂ dV = 0 (eq. 18.60): residual {residual:.3e}",
                options.eas.name
            ));
        }
        let shear = if !options.ans_shear {
            ShearTying::None
        } else {
            match I::N_NODES {
                4 => ShearTying::DvorkinBathe,
                8 | 9 => {
                    ShearTying::Quadratic(ShearTyingScheme::for_nodes(I::N_NODES).expect("8 or 9 nodes"))
                }
                n => {
                    return Err(format!(
                        "{}: ANS transverse shear is defined for 4-node (Dvorkin–Bathe), 8-node (MITC8) and \
                         9-node (MITC9) elements, not {n}-node ones",
                        I::NAME
                    ))
                }
            }
        };
        let thickness_nodes = if options.thickness_ans {
            Some(position_dofs::<I>()?)
        } else {
            None
        };
        let centre = if n_alpha > 0 {
            let sd = shape_derivatives::<I, f64>([0.0; 3], half);
            let q0v = as_vectors(q0);
            let gather = |b: &[f64]| -> Vector3<f64> { b.iter().zip(&q0v).map(|(bi, qi)| qi * *bi).sum() };
            let g0 = [gather(&sd.n_x), gather(&sd.n_y), gather(&sd.n_z)];
            let (a, det, r) =
                local_map(&g0).map_err(|e| format!("{} at the element centre: {e}", I::NAME))?;
            Some((strain_map(&a), det, r))
        } else {
            None
        };
        let reference = if n_alpha > 0 {
            (as_vectors(q0), half)
        } else {
            (Vec::new(), half)
        };
        Ok(Self {
            material,
            layers,
            law: options.law,
            eas: options.eas,
            shear,
            thickness_nodes,
            shape_values: shape_derivatives::<I, f64>,
            centre,
            reference,
        })
    }

    /// `det J₀` of the reference at `(ξ, η, 0)`, on the midsurface below the point `xi`.
    fn midsurface_determinant(&self, xi: [f64; 3]) -> Result<f64, String> {
        let (q0, half) = &self.reference;
        let sd = (self.shape_values)([xi[0], xi[1], 0.0], *half);
        let gather = |b: &[f64]| -> Vector3<f64> { b.iter().zip(q0).map(|(bi, qi)| qi * *bi).sum() };
        let (_, det, _) = local_map(&[gather(&sd.n_x), gather(&sd.n_y), gather(&sd.n_z)])?;
        if det.is_finite() && det > 0.0 {
            Ok(det)
        } else {
            Err(format!(
                "degenerate reference midsurface at (ξ, η) = ({:.3}, {:.3})",
                xi[0], xi[1]
            ))
        }
    }

    /// The layer containing the thickness coordinate `ζ` (the last one whose lower interface
    /// is below `ζ`; 0 for one isotropic layer).
    fn layer_of(&self, zeta: f64) -> usize {
        match &self.layers {
            None => 0,
            Some(LayerStiffness { interfaces: z, .. }) => {
                z[1..z.len() - 1].iter().take_while(|&&zk| zk < zeta).count()
            }
        }
    }

    fn shear_sites(&self) -> Vec<([f64; 2], [f64; 2])> {
        // (C_xz site, C_yz site) pairs
        match self.shear {
            ShearTying::None => vec![],
            ShearTying::DvorkinBathe => vec![([0.0, -1.0], [-1.0, 0.0]), ([0.0, 1.0], [1.0, 0.0])],
            ShearTying::Quadratic(_) => tying_points_xz().iter().map(|p| (*p, [p[1], p[0]])).collect(),
        }
    }

    /// Weights of the tying strains of `C_xz` at `(ξ, η)` (those of `C_yz` by symmetry).
    fn shear_weights(&self, xi: f64, eta: f64) -> Vec<f64> {
        match self.shear {
            ShearTying::None => vec![],
            ShearTying::DvorkinBathe => vec![0.5 * (1.0 - eta), 0.5 * (1.0 + eta)],
            ShearTying::Quadratic(scheme) => scheme.weights(xi, eta).to_vec(),
        }
    }
}

impl Density<6> for Continuum {
    type Point = ContinuumPoint;

    fn name(&self) -> &'static str {
        "continuum"
    }

    fn measure(&self) -> Measure {
        Measure::Volume
    }

    fn n_enhanced(&self) -> usize {
        self.eas.len()
    }

    fn enhancement<'a>(&self, point: &'a ContinuumPoint) -> &'a [f64] {
        &point.enhancement
    }

    fn linear_map<'a>(&self, point: &'a ContinuumPoint) -> Option<&'a [[f64; 6]; 6]> {
        Some(&point.t)
    }

    /// `r_x, r_y, r_z` at the point (0–2); then `r_x, r_z` at the `C_xz` and `r_y, r_z` at the
    /// `C_yz` tying points of the layer; then `r_z` at the nodes of the layer.
    fn kinematics(&self) -> Vec<KinematicVector> {
        let d = |derivative: [u8; 3], site: Site| KinematicVector { derivative, site };
        let mut v = vec![
            KinematicVector::at_point([1, 0, 0]),
            KinematicVector::at_point([0, 1, 0]),
            KinematicVector::at_point([0, 0, 1]),
        ];
        let sites = self.shear_sites();
        for (pxz, _) in &sites {
            v.push(d([1, 0, 0], Site::Layer(*pxz)));
            v.push(d([0, 0, 1], Site::Layer(*pxz)));
        }
        for (_, pyz) in &sites {
            v.push(d([0, 1, 0], Site::Layer(*pyz)));
            v.push(d([0, 0, 1], Site::Layer(*pyz)));
        }
        if let Some((nodes, _)) = &self.thickness_nodes {
            for p in nodes {
                v.push(d([0, 0, 1], Site::Layer(*p)));
            }
        }
        v
    }

    fn prepare(&self, xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<ContinuumPoint>, String> {
        let (a, det, frame) = local_map(g0)?;
        if det.is_nan() || det <= 0.0 {
            return Err(format!(
                "left-handed or degenerate reference: det [R_x R_y R_z] = {det:.3e} (the transverse slope \
                 points against the normal of the node ordering)"
            ));
        }
        let one = |prim| vec![InvariantTerm { coef: 1.0, prim }];
        let ns = self.shear_sites().len();
        let (cxz, cyz) = if ns == 0 {
            (one(Primitive::Dot(0, 2)), one(Primitive::Dot(1, 2)))
        } else {
            let wxz = self.shear_weights(xi[0], xi[1]);
            let wyz = self.shear_weights(xi[1], xi[0]);
            let xz = (0..ns)
                .map(|t| InvariantTerm {
                    coef: wxz[t],
                    prim: Primitive::Dot(3 + 2 * t, 4 + 2 * t),
                })
                .collect();
            let yz = (0..ns)
                .map(|t| InvariantTerm {
                    coef: wyz[t],
                    prim: Primitive::Dot(3 + 2 * ns + 2 * t, 4 + 2 * ns + 2 * t),
                })
                .collect();
            (xz, yz)
        };
        let czz = match &self.thickness_nodes {
            None => one(Primitive::Dot(2, 2)),
            Some((_, dofs)) => {
                let first = 3 + 4 * ns;
                let n = (self.shape_values)([xi[0], xi[1], 0.0], [1.0; 3]).n;
                dofs.iter()
                    .enumerate()
                    .map(|(node, &k)| InvariantTerm {
                        coef: n[k],
                        prim: Primitive::Dot(first + node, first + node),
                    })
                    .collect()
            }
        };
        // The covariant metric C = [C_xx, C_yy, C_zz, C_xy, C_xz, C_yz] (with tying), and
        // the invariants: the local strain components E_r = Σ_c T_rc C_c (plus the constant
        // −T C₀, kept as the offset `c0`).
        let metric = [
            one(Primitive::Dot(0, 0)),
            one(Primitive::Dot(1, 1)),
            czz,
            one(Primitive::Dot(0, 1)),
            cxz,
            cyz,
        ];
        let t = strain_map(&a);
        let invariants = Invariants {
            terms: metric.to_vec(),
        };
        let mut cref = [0.0; 6];
        invariants.eval(g0, &mut cref);
        let c0 = std::array::from_fn(|r| (0..6).map(|c| t[r][c] * cref[c]).sum());
        let enhancement = match self.centre {
            None => vec![],
            Some((t0, det0, frame0)) => {
                // G = s · T₀ M̂(ξ), a tensor in the centre frame, rotated into the frame of the
                // point (where the compatible strain lives); s = det J₀(0)/det J₀(ξ) for modes
                // even in ζ, det J₀(ξ, η, 0)/det J₀(ξ) for modes odd in ζ (module docs).
                let columns = self.eas.modes;
                let det_mid = if columns.iter().any(|c| c.powers[2] % 2 == 1) {
                    self.midsurface_determinant(xi)?
                } else {
                    det0
                };
                let mut out = Vec::with_capacity(6 * self.eas.len());
                for (m, column) in self.eas.basis(xi).into_iter().zip(columns) {
                    let s = if column.powers[2] % 2 == 1 {
                        det_mid / det
                    } else {
                        det0 / det
                    };
                    let centre: [f64; 6] = std::array::from_fn(|r| {
                        s * (0..6).map(|c| local_from_natural(&t0, m, r, c)).sum::<f64>()
                    });
                    out.extend(rotate_tensor(centre, &frame0, &frame));
                }
                out
            }
        };
        Ok(Prepared {
            point: ContinuumPoint {
                t,
                c0,
                enhancement,
                layer: self.layer_of(xi[2]),
            },
            invariants,
        })
    }

    /// Linear elasticity in the strain components: exactly quadratic.
    fn quadratic(&self) -> bool {
        true
    }

    #[inline(always)]
    fn density<D: Scalar>(&self, args: &[D; 6], p: &ContinuumPoint) -> D {
        let e = [
            args[0] - p.c0[0],
            args[1] - p.c0[1],
            args[2] - p.c0[2],
            args[3] - p.c0[3],
            args[4] - p.c0[4],
            args[5] - p.c0[5],
        ];
        let m = match (&self.material, &self.layers) {
            (ContinuumMaterial::Isotropic(m), _) => m,
            (_, Some(LayerStiffness { stiffness, .. })) => {
                // ψ = ½ εᵀ C ε with engineering shears ε = [E₁₁, E₂₂, E₃₃, 2E₁₂, 2E₁₃, 2E₂₃]
                let c = &stiffness[p.layer];
                let eps = [e[0], e[1], e[2], e[3] * 2.0, e[4] * 2.0, e[5] * 2.0];
                let mut psi = D::zero();
                for i in 0..6 {
                    let mut ci = eps[0] * c[i][0];
                    for j in 1..6 {
                        ci += eps[j] * c[i][j];
                    }
                    psi += eps[i] * ci * 0.5;
                }
                return psi;
            }
            (ContinuumMaterial::Layered(_), None) => unreachable!("a layered section has its stiffness"),
        };
        match self.law {
            ContinuumLaw::Svk => {
                let tr = e[0] + e[1] + e[2];
                let mu = m.shear_modulus();
                tr * tr * (0.5 * m.lame_lambda())
                    + (e[0] * e[0]
                        + e[1] * e[1]
                        + e[2] * e[2]
                        + (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]) * 2.0)
                        * mu
            }
            ContinuumLaw::Decoupled => {
                crate::kirchhoff::plane_stress_energy([e[0], e[1], e[3] * 2.0], m)
                    + (e[4] * e[4] + e[5] * e[5]) * (2.0 * SHEAR_CORRECTION * m.shear_modulus())
                    + e[2] * e[2] * (0.5 * m.young)
            }
        }
    }

    /// The local Green–Lagrange strain `E = args − T C₀` the energy is written in (with the
    /// ANS tyings and the enhanced strains `G α` of the options: the assumed and enhanced
    /// strain is reported) and `S = ∂ψ/∂E` of this density by AD (any law, any layer).
    fn local_state(&self, args: &[f64; 6], p: &ContinuumPoint, _zeta: f64) -> Option<LocalState> {
        let (psi, d) = energy_gradient(|a| self.density(a, p), *args);
        Some(LocalState {
            strain: std::array::from_fn(|k| args[k] - p.c0[k]),
            stress: stress_of_tensor_gradient(d),
            energy_density: psi,
            layer: p.layer,
        })
    }

    fn layer_interfaces(&self) -> Vec<f64> {
        self.material.interfaces()
    }
}

/// Entry `(r, c)` of the map of a natural-coordinate enhanced strain `m` (tensor components
/// in the module's Voigt order) to local components with the centre map `T₀`: the covariant
/// tensor `m` enters `T₀` as a metric change `ΔC = 2 m`.
#[inline]
fn local_from_natural(t0: &[[f64; 6]; 6], m: [f64; 6], r: usize, c: usize) -> f64 {
    t0[r][c] * 2.0 * m[c]
}

/// A continuum shell element: the model is a [`Term`] without EAS, an [`EasTerm`] with.
pub type ContinuumElement<I> = AncfElement<I, Term<I, Continuum, 6>>;
/// A continuum shell element with `A` condensed enhanced parameters.
pub type ContinuumEasElement<I, const A: usize> = AncfElement<I, EasTerm<I, Continuum, 6, A>>;

/// The Gauss rule of the continuum energy for the options (one layer through the thickness).
pub fn continuum_rule<I: Interpolation>(options: &ContinuumOptions) -> Result<CellRule, String> {
    layered_rule::<I>(options, &[-1.0, 1.0])
}

/// The Gauss rule of the continuum energy for the options on the layers with the
/// interfaces `interfaces` (`ζ`, increasing from −1 to 1): `nζ` Gauss points in each layer
/// (the layer's rule mapped to `[ζ_k, ζ_k+1]`, weights scaled by `(ζ_k+1 − ζ_k)/2`), so
/// that the discontinuous stiffness is integrated layer by layer.
pub fn layered_rule<I: Interpolation>(
    options: &ContinuumOptions,
    interfaces: &[f64],
) -> Result<CellRule, String> {
    let deg = |axis: usize| I::MONOMIALS.iter().map(|m| m[axis] as usize).max().unwrap_or(0);
    let [nx, ny, nz] = options.rule.unwrap_or([deg(0) + 1, deg(1) + 1, 2]);
    if [nx, ny, nz].iter().any(|&n| n == 0 || n > 10) {
        return Err(format!(
            "continuum rule {:?}: Gauss points per direction must be 1 … 10",
            [nx, ny, nz]
        ));
    }
    if I::MONOMIALS.iter().all(|m| m[2] == 0) {
        return Err(format!(
            "{}: the continuum energy needs a through-thickness field (nodal r_z)",
            I::NAME
        ));
    }
    let layer = gauss_legendre(nz);
    let mut zeta = ancf_core::quadrature::Rule1d {
        points: Vec::new(),
        weights: Vec::new(),
    };
    for w in interfaces.windows(2) {
        let (mid, half) = (0.5 * (w[0] + w[1]), 0.5 * (w[1] - w[0]));
        for (z, wt) in layer.points.iter().zip(&layer.weights) {
            zeta.points.push(mid + half * z);
            zeta.weights.push(half * wt);
        }
    }
    Ok(CellRule::volume(&gauss_legendre(nx), &gauss_legendre(ny), &zeta))
}

fn half_extents(thickness: f64, length: f64, width: f64) -> Result<[f64; 3], String> {
    if [thickness, length, width]
        .iter()
        .any(|x| !(x.is_finite() && *x > 0.0))
    {
        return Err(format!(
            "element length, width and thickness must be positive, got {length}, {width}, {thickness}"
        ));
    }
    Ok([0.5 * length, 0.5 * width, 0.5 * thickness])
}

/// Build the element of a continuum model (`make` turns the density, rule, half extents and
/// reference coordinates into the term).
fn continuum_element<I: Interpolation, M: ancf_core::element::EnergyModel<I>>(
    material: ContinuumMaterial,
    [thickness, length, width]: [f64; 3],
    q0: Vec<f64>,
    options: ContinuumOptions,
    make: impl FnOnce(Continuum, CellRule, [f64; 3], &[f64]) -> Result<M, String>,
) -> Result<AncfElement<I, M>, String> {
    let half = half_extents(thickness, length, width)?;
    let interfaces = material.interfaces();
    let density = Continuum::new::<I>(material, &options, half, &q0)?;
    let model = make(density, layered_rule::<I>(&options, &interfaces)?, half, &q0)?;
    Ok(AncfElement::new(
        format!("{} {}", I::NAME, options.name()),
        model,
        half,
        q0,
    ))
}

/// A continuum element without enhanced strains (`options.eas` must be `None`).
pub fn continuum_plain<I: Interpolation>(
    material: impl Into<ContinuumMaterial>,
    thickness: f64,
    length: f64,
    width: f64,
    q0: Vec<f64>,
    options: ContinuumOptions,
) -> Result<ContinuumElement<I>, String> {
    continuum_element(
        material.into(),
        [thickness, length, width],
        q0,
        options,
        Term::new,
    )
}

/// A continuum element with `A` condensed enhanced parameters.
pub fn continuum_eas<I: Interpolation, const A: usize>(
    material: impl Into<ContinuumMaterial>,
    thickness: f64,
    length: f64,
    width: f64,
    q0: Vec<f64>,
    options: ContinuumOptions,
) -> Result<ContinuumEasElement<I, A>, String> {
    continuum_element(
        material.into(),
        [thickness, length, width],
        q0,
        options,
        EasTerm::new,
    )
}

/// The largest EAS space [`continuum`] builds from a runtime space (larger ones by type,
/// with [`continuum_eas`]).
pub const MAX_EAS_BY_NAME: usize = 9;

/// A continuum element of any EAS space of up to [`MAX_EAS_BY_NAME`] parameters, boxed.
pub fn continuum<I: Interpolation>(
    material: impl Into<ContinuumMaterial>,
    thickness: f64,
    length: f64,
    width: f64,
    q0: Vec<f64>,
    options: ContinuumOptions,
) -> Result<Box<dyn Element>, String> {
    let material: ContinuumMaterial = material.into();
    macro_rules! by_size {
        ($($a:literal)*) => {
            match options.eas.len() {
                0 => Box::new(continuum_plain::<I>(material, thickness, length, width, q0, options)?),
                $($a => Box::new(continuum_eas::<I, $a>(material, thickness, length, width, q0, options)?),)*
                n => {
                    return Err(format!(
                        "EAS space \"{}\" has {n} parameters; spaces of 1 to {} parameters are built by \
                         name (build larger ones by type with continuum_eas::<I, {n}>)",
                        options.eas.name, MAX_EAS_BY_NAME
                    ))
                }
            }
        };
    }
    let element: Box<dyn Element> = by_size!(1 2 3 4 5 6 7 8 9);
    // An enhanced space the rule cannot resolve (e.g. nine thickness modes on a 2 × 2 rule)
    // makes ∂²W/∂α² singular: refuse it here rather than return an element whose energy
    // is not a number.
    if !options.eas.is_empty() {
        let q0 = element.reference_coordinates().to_vec();
        if let Err(e) = element.energy(&q0) {
            return Err(format!(
                "{}: the EAS space \"{}\" ({} parameters) is singular on this element and rule: {e}",
                I::NAME,
                options.eas.name,
                options.eas.len()
            ));
        }
    }
    Ok(element)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A steel-like material and the reference coordinates of a flat unit-square 4-node
    /// element, h = 0.05.
    fn unit_square_shell4() -> (Elastic, Vec<f64>) {
        use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
        let m = Elastic::new(2.1e11, 0.3, 0.0).unwrap();
        let q0 = nodal_coordinates::<crate::Shell4, _>(
            &BilinearQuad::rectangle(1.0, 1.0, 0.05),
            [0.5, 0.5, 0.025],
        );
        (m, q0)
    }

    #[test]
    fn a_singular_eas_space_is_refused_when_built() {
        let (m, q0) = unit_square_shell4();
        let options = ContinuumOptions {
            eas: EasSpace::SOLID_SHELL9,
            ..Default::default()
        };
        let e = continuum::<crate::Shell4>(m, 0.05, 1.0, 1.0, q0, options)
            .err()
            .expect("refused");
        assert!(e.contains("solid-shell9") && e.contains("singular"), "{e}");
    }

    /// A continuum element whose transverse slopes point against the normal of its node
    /// ordering has a negative Jacobian determinant: refused when built, with the point
    /// named, never integrated with a negative volume.
    #[test]
    fn an_inverted_reference_is_refused_when_built() {
        let (m, q0) = unit_square_shell4();
        assert!(
            continuum::<crate::Shell4>(m, 0.05, 1.0, 1.0, q0.clone(), ContinuumOptions::default()).is_ok()
        );
        let mut flipped = q0;
        for (k, d) in crate::Shell4::DOFS.iter().enumerate() {
            if d.functional.dz == 1 {
                for a in 0..3 {
                    flipped[3 * k + a] = -flipped[3 * k + a];
                }
            }
        }
        let e = continuum::<crate::Shell4>(m, 0.05, 1.0, 1.0, flipped, ContinuumOptions::default())
            .err()
            .expect("refused");
        assert!(
            e.contains("inverted reference geometry") && e.contains("(ξ, η, ζ)"),
            "{e}"
        );
    }

    #[test]
    fn every_eas_space_satisfies_the_patch_condition() {
        for s in EasSpace::STANDARD {
            assert!(s.patch_condition_residual() < 1e-15, "{}", s.name);
        }
    }

    /// The Chrono-equivalent variants (and every continuum term: a quadratic density over
    /// dot products) take the lane-batched path, with the EAS parameters condensed in
    /// closed form; the oracle property tests check its numbers.
    #[test]
    fn peer_variants_take_the_batched_path() {
        use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
        let m = Elastic::new(2.1e11, 0.3, 0.0).unwrap();
        let h = 0.05;
        fn q0<I: Interpolation>(h: f64) -> Vec<f64> {
            nodal_coordinates::<I, _>(&BilinearQuad::rectangle(1.0, 1.0, h), [0.5, 0.5, 0.5 * h])
        }
        let opts = |ans: bool, eas: EasSpace| ContinuumOptions {
            ans_shear: ans,
            thickness_ans: ans,
            eas,
            ..Default::default()
        };
        let e3423 = continuum_eas::<crate::Shell4, 5>(
            m,
            h,
            1.0,
            1.0,
            q0::<crate::Shell4>(h),
            opts(true, EasSpace::YAMASHITA5),
        )
        .unwrap();
        let batch = e3423.model().term().batch().expect("3423-like batched");
        assert!(batch.condenses());
        let e3443 = continuum_plain::<crate::ShellFp48>(
            m,
            h,
            1.0,
            1.0,
            q0::<crate::ShellFp48>(h),
            opts(false, EasSpace::NONE),
        )
        .unwrap();
        assert!(e3443.model().batch().is_some(), "3443-like batched");
        let e3833 = continuum_plain::<crate::Shell8Q>(
            m,
            h,
            1.0,
            1.0,
            q0::<crate::Shell8Q>(h),
            opts(false, EasSpace::NONE),
        )
        .unwrap();
        assert!(e3833.model().batch().is_some(), "3833-like batched");
    }

    #[test]
    fn strain_map_of_the_identity_is_half_the_metric_change() {
        let t = strain_map(&Matrix3::identity());
        for (r, row) in t.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                let expect = if r == c { 0.5 } else { 0.0 };
                assert_eq!(*v, expect, "({r}, {c})");
            }
        }
    }
}
