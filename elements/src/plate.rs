//! Thin plate elements: an interpolation with the Kirchhoff energy.

use crate::kirchhoff::{CurvatureMeasure, Kirchhoff, KirchhoffMembrane, Parts};
use ancf_core::element::{AncfElement, EnergyModel};
use ancf_core::geometry::StripLengths;
use ancf_core::interpolation::Interpolation;
use ancf_core::lanes::DualBatch;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::Vector3;
use ancf_core::quadrature::{CellRule, RuleKind};
use ancf_core::scalar::Scalar;
use ancf_core::term::Term;
use serde::{Deserialize, Serialize};

/// Options of a thin plate element: quadrature per energy part and the curvature measure.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, ancf_derive::Documented)]
#[serde(deny_unknown_fields, default)]
pub struct ThinPlateOptions {
    /// Quadrature of the membrane energy per direction, `{ gauss = n }` or
    /// `{ lobatto = n }` (default `{ gauss = 3 }`); a rule other than the bending rule splits
    /// the energy into two terms (disjoint rules against membrane locking).
    pub membrane_rule: RuleKind,
    /// Quadrature of the bending energy per direction (default `{ gauss = 3 }`).
    pub bending_rule: RuleKind,
    /// Curvature measure: `thesis` (`r_αβ·n/|n|³`, thesis eq. 6.21, the default) or
    /// `unit-normal` (`r_αβ·n/|n|`).
    pub curvature: CurvatureMeasure,
    /// Kinematics: `standard` (one nominal length and width per element, the default) or
    /// `element-specific` (the lengths and widths of the material strips through each point,
    /// thesis Section 13, eq. 13.42: no gaps between curved element edges).
    pub kinematics: Kinematics,
}

/// The lengths and widths the shape functions of a thin element are evaluated with.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kinematics {
    /// One nominal length `L` and width `W` per element (thesis eq. 8.38).
    #[default]
    Standard,
    /// The lengths `L(η)` and widths `W(ξ)` of the material strips through each point
    /// (thesis Section 13, eq. 13.42), measured on the reference map.
    ElementSpecific,
}

impl Default for ThinPlateOptions {
    fn default() -> Self {
        Self {
            membrane_rule: RuleKind::Gauss(3),
            bending_rule: RuleKind::Gauss(3),
            curvature: CurvatureMeasure::Thesis,
            kinematics: Kinematics::Standard,
        }
    }
}

impl ThinPlateOptions {
    /// The same rule for both parts.
    pub fn gauss(n: usize) -> Self {
        Self {
            membrane_rule: RuleKind::Gauss(n),
            bending_rule: RuleKind::Gauss(n),
            ..Self::default()
        }
    }
}

/// A Kirchhoff term with its lane-batched forces and tangents ([`DualBatch`]: the invariants
/// with their triple products, the chain rule and the tangent eight integration points at a
/// time, the density on compact duals per point). Everything else — energy, the oracle,
/// the point-by-point paths, stress recovery — is the term's, through [`Deref`](std::ops::Deref).
#[derive(Clone, Debug)]
pub struct KirchhoffTerm<I: Interpolation> {
    term: Term<I, Kirchhoff, 6>,
    batch: Option<DualBatch<6>>,
}

impl<I: Interpolation> KirchhoffTerm<I> {
    /// The term with its batch.
    pub fn new(term: Term<I, Kirchhoff, 6>) -> Self {
        let batch = DualBatch::new(term.density(), term.points(), term.n_vec(), I::N_SHAPE);
        Self { term, batch }
    }

    /// The term.
    pub fn term(&self) -> &Term<I, Kirchhoff, 6> {
        &self.term
    }

    /// The lane-batched evaluation, if the term has one.
    pub fn batch(&self) -> Option<&DualBatch<6>> {
        self.batch.as_ref()
    }

    /// Internal forces `Q = ∂W/∂q` by the fast path, accumulated into `f`; returns `W`
    /// ([`Term::add_force`], lane-batched).
    pub fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        let t = &self.term;
        match &self.batch {
            Some(b) => b.add_force(t.density(), t.points(), q, f),
            None => t.add_force(q, f),
        }
    }

    /// Forces and the upper block triangle of the tangent by the fast path, accumulated;
    /// returns `W` ([`Term::add_force_tangent_upper`], lane-batched).
    pub fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        let t = &self.term;
        match &self.batch {
            Some(b) => b.add_force_tangent(t.density(), t.points(), q, f, k),
            None => t.add_force_tangent_upper(q, f, k),
        }
    }
}

impl<I: Interpolation> std::ops::Deref for KirchhoffTerm<I> {
    type Target = Term<I, Kirchhoff, 6>;
    fn deref(&self) -> &Self::Target {
        &self.term
    }
}

/// The Kirchhoff energy of a thin plate: one term when membrane and bending share a rule,
/// two terms otherwise.
// One model per element, both variants a few hundred bytes: boxing would add an indirection
// on the element's hot path and save nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum KirchhoffModel<I: Interpolation> {
    /// Membrane and bending on one rule.
    Combined(KirchhoffTerm<I>),
    /// Membrane and bending on their own rules.
    Split(Term<I, KirchhoffMembrane, 3>, KirchhoffTerm<I>),
}

impl<I: Interpolation> EnergyModel<I> for KirchhoffModel<I> {
    fn energy(&self, q: &[f64]) -> f64 {
        match self {
            Self::Combined(t) => t.energy(q),
            Self::Split(m, b) => m.energy(q) + b.energy(q),
        }
    }
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        match self {
            Self::Combined(t) => t.add_force(q, f),
            Self::Split(m, b) => m.add_force(q, f) + b.add_force(q, f),
        }
    }
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        match self {
            Self::Combined(t) => t.add_force_tangent_upper(q, f, k),
            Self::Split(m, b) => m.add_force_tangent_upper(q, f, k) + b.add_force_tangent_upper(q, f, k),
        }
    }
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        match self {
            Self::Combined(t) => t.energy_generic(q),
            Self::Split(m, b) => m.energy_generic(q) + b.energy_generic(q),
        }
    }
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        match self {
            Self::Combined(t) => t.add_force_pointwise(q, f),
            Self::Split(m, b) => m.add_force_pointwise(q, f) + b.add_force_pointwise(q, f),
        }
    }
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        match self {
            Self::Combined(t) => t.add_force_tangent_pointwise(q, f, k),
            Self::Split(m, b) => {
                m.add_force_tangent_pointwise(q, f, k) + b.add_force_tangent_pointwise(q, f, k)
            }
        }
    }
    fn add_discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        mut k: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        Ok(match self {
            Self::Combined(t) => t.add_discrete_gradient(q0, q1, chi, f, k),
            Self::Split(m, b) => {
                m.add_discrete_gradient(q0, q1, chi, f, k.as_deref_mut())
                    + b.add_discrete_gradient(q0, q1, chi, f, k)
            }
        })
    }
    /// At the points of the bending rule: the bending term's density reads the membrane
    /// strain and the curvature from its invariants ([`Kirchhoff`]'s `local_state`).
    fn recover(
        &self,
        ctx: &ancf_core::stress::RecoveryContext<'_>,
        q: &[f64],
    ) -> Option<Result<ancf_core::stress::ElementRecovery, String>> {
        match self {
            Self::Combined(t) => t.recover(ctx, q),
            Self::Split(_, b) => b.recover(ctx, q),
        }
    }
}

/// A thin gradient-deficient plate element.
pub type ThinPlate<I> = AncfElement<I, KirchhoffModel<I>>;

/// Build a thin plate element of interpolation `I` with nominal length `L`, width `W`
/// (the parametric scaling of the slopes), thickness `h` and reference coordinates `q0`.
pub fn thin_plate<I: Interpolation>(
    material: Elastic,
    thickness: f64,
    length: f64,
    width: f64,
    q0: Vec<f64>,
    options: ThinPlateOptions,
) -> Result<ThinPlate<I>, String> {
    thin_plate_on_strips(material, thickness, length, width, q0, options, None)
}

/// [`thin_plate`] with element-specific strip lengths and widths (thesis eq. 13.42) when
/// `strips` is given: every term and the element's positions and loads use them.
pub fn thin_plate_on_strips<I: Interpolation>(
    material: Elastic,
    thickness: f64,
    length: f64,
    width: f64,
    q0: Vec<f64>,
    options: ThinPlateOptions,
    strips: Option<StripLengths>,
) -> Result<ThinPlate<I>, String> {
    material.validate()?;
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(format!("thickness must be positive and finite, got {thickness}"));
    }
    options.membrane_rule.validate()?;
    options.bending_rule.validate()?;
    let half = [0.5 * length, 0.5 * width, 0.5 * thickness];
    let rule = |r: RuleKind| {
        let r1 = r.rule();
        CellRule::surface(&r1, &r1)
    };
    let kirchhoff = |parts| Kirchhoff {
        material,
        thickness,
        curvature: options.curvature,
        parts,
    };
    let model = if options.membrane_rule == options.bending_rule {
        KirchhoffModel::Combined(KirchhoffTerm::new(Term::with_strips_or_new(
            kirchhoff(Parts {
                membrane: true,
                bending: true,
            }),
            rule(options.bending_rule),
            half,
            strips.as_ref(),
            &q0,
        )?))
    } else {
        KirchhoffModel::Split(
            Term::with_strips_or_new(
                KirchhoffMembrane { material, thickness },
                rule(options.membrane_rule),
                half,
                strips.as_ref(),
                &q0,
            )?,
            KirchhoffTerm::new(Term::with_strips_or_new(
                kirchhoff(Parts {
                    membrane: false,
                    bending: true,
                }),
                rule(options.bending_rule),
                half,
                strips.as_ref(),
                &q0,
            )?),
        )
    };
    let name = format!(
        "{} kirchhoff {:?}/{:?}{}",
        I::NAME,
        options.membrane_rule,
        options.bending_rule,
        if strips.is_some() { " element-specific" } else { "" }
    );
    let element = AncfElement::new(name, model, half, q0);
    Ok(match strips {
        Some(s) => element.with_strips(s),
        None => element,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Thin36C0, Thin36C1, Thin48C1};
    use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
    use ancf_core::quadrature::RuleKind;

    /// `max |a − b| / max |b|`.
    fn rel_max_diff(a: &[f64], b: &[f64]) -> f64 {
        let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
    }

    /// The lane-batched forces and tangent equal the point-by-point ones (the same
    /// derivatives, summed in another order) on a distorted, bent element: nine points (a
    /// block of eight and a one-point remainder), 25 points, and a split membrane rule.
    fn batched_equals_pointwise<I: Interpolation>(options: ThinPlateOptions) {
        let (l, w, h) = (0.9, 1.1, 0.05);
        let quad = BilinearQuad {
            corners: [
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(l * 1.03, w * 0.02, 0.0),
                Vector3::new(l * 0.98, w * 1.04, 0.01),
                Vector3::new(-l * 0.02, w * 0.97, 0.0),
            ],
            half_thickness: 0.5 * h,
        };
        let q0 = nodal_coordinates::<I, _>(&quad, [0.5 * l, 0.5 * w, 0.5 * h]);
        let q: Vec<f64> = q0
            .iter()
            .enumerate()
            .map(|(i, x)| x + 0.03 * (1.7 * i as f64).sin())
            .collect();
        let material = Elastic::new(1e7, 0.3, 0.0).unwrap();
        let el = thin_plate::<I>(material, h, l, w, q0, options).unwrap();
        let model = el.model();
        let terms: Vec<&KirchhoffTerm<I>> = match model {
            KirchhoffModel::Combined(t) => vec![t],
            KirchhoffModel::Split(_, b) => vec![b],
        };
        assert!(
            terms.iter().all(|t| t.batch().is_some()),
            "{}: not batched",
            I::NAME
        );
        let n = 3 * I::N_SHAPE;
        let (mut f, mut k, mut fp, mut kp) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n * n]);
        let wb = model.add_force_tangent_upper(&q, &mut f, &mut k);
        let wp = model.add_force_tangent_pointwise(&q, &mut fp, &mut kp);
        let mut fq = vec![0.0; n];
        let wq = model.add_force(&q, &mut fq);
        // round-off of the reordered sums over the points and of the GEMM: a few ulps of
        // the largest entry (measured ≤ 1e-14)
        let tol = 1e-12;
        assert!((wb - wp).abs() <= tol * wp.abs() && (wq - wp).abs() <= tol * wp.abs());
        for (what, e) in [
            ("Q", rel_max_diff(&f, &fp)),
            ("Q (force only)", rel_max_diff(&fq, &fp)),
            ("K", rel_max_diff(&k, &kp)),
        ] {
            assert!(
                e <= tol,
                "{} {options:?}: batched {what} differs by {e:e}",
                I::NAME
            );
        }
    }

    /// `gauss(n)` gives both parts the `n`-point rule and leaves the rest at the defaults.
    #[test]
    fn gauss_sets_the_rule_of_both_parts() {
        let defaults = ThinPlateOptions::default();
        for n in [1, 2, 4, 5] {
            let o = ThinPlateOptions::gauss(n);
            assert_eq!(
                (o.membrane_rule, o.bending_rule),
                (RuleKind::Gauss(n), RuleKind::Gauss(n))
            );
            assert_eq!(
                (o.curvature, o.kinematics),
                (defaults.curvature, defaults.kinematics)
            );
        }
    }

    #[test]
    fn batched_kirchhoff_terms_equal_the_pointwise_ones() {
        batched_equals_pointwise::<Thin48C1>(ThinPlateOptions::gauss(3));
        batched_equals_pointwise::<Thin36C1>(ThinPlateOptions::gauss(5));
        batched_equals_pointwise::<Thin36C0>(ThinPlateOptions {
            membrane_rule: RuleKind::Gauss(2),
            curvature: CurvatureMeasure::UnitNormal,
            ..ThinPlateOptions::gauss(3)
        });
    }
}
