//! `[[constraint]]`: the library constraints of `ancf_core::constraint` in a scene, for
//! dynamic analyses (scaled index-3 generalized-α with Lagrange multipliers,
//! `ancf_solvers::dynamics::integrate_constrained`).

use super::{BuiltScene, SceneError, SceneFile};
use ancf_core::constraint::{
    Constraint, DistanceToPoint, PrescribedMotion, RevoluteJoint, SphericalJoint, Tie,
};
use ancf_core::interpolation::Functional;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use toml::Spanned;

/// A constraint `Φ(q, t) = 0` enforced by a Lagrange multiplier (`analysis.kind = "dynamic"`
/// only): `kind = "spherical"` (the position of every node of `at`, a node set or point,
/// held at its reference position, or at `point` for a single node), `"revolute"` (the node
/// `at` held at its reference position or `point`, hinged about `axis`: the material line
/// along the axis stays along it; the node must carry the slopes along which `axis` has
/// components), `"tie"` (the nodal vector `vector` at `at` equal to `to_vector` at `to`:
/// position or slope continuity), `"prescribed"` (component `component` of `vector` at `at`
/// moves at the constant `velocity` from its reference value) or `"distance"` (a rigid link
/// from the node `at` to the point `point`, of their reference distance).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct ConstraintSpec {
    /// `spherical`, `revolute`, `tie`, `prescribed` or `distance`.
    pub kind: Spanned<String>,
    /// The constrained node: a named point (`spherical`: also a node set).
    pub at: Spanned<String>,
    /// `spherical`, `revolute`: the point of space the node is held at (default its
    /// reference position); `distance`: the other end of the link (required) [m].
    #[serde(default)]
    pub point: Option<[f64; 3]>,
    /// `revolute`: the hinge axis (any length).
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    /// `tie`: the other node (a named point).
    #[serde(default)]
    pub to: Option<Spanned<String>>,
    /// `tie`, `prescribed`: the nodal vector at `at`, `r` (default), `r_x`, `r_y`, `r_z`, ...
    #[serde(default)]
    pub vector: Option<Spanned<String>>,
    /// `tie`: the nodal vector at `to` (default `vector`).
    #[serde(default)]
    pub to_vector: Option<Spanned<String>>,
    /// `prescribed`: the component, `x`, `y` or `z`.
    #[serde(default)]
    pub component: Option<Spanned<String>>,
    /// `prescribed`: the constant velocity of the coordinate [m/s or 1/s] (`u(t) = v t`).
    #[serde(default)]
    pub velocity: Option<f64>,
}

/// The constraint kinds.
pub const CONSTRAINT_KINDS: [&str; 5] = ["spherical", "revolute", "tie", "prescribed", "distance"];

impl SceneFile {
    /// The scene's `[[constraint]]`s on the built model (every name, kind and field
    /// checked; a field the kind does not use is refused).
    pub fn constraints(&self, built: &BuiltScene) -> Result<Vec<Box<dyn Constraint>>, SceneError> {
        let (model, mesh) = (&built.model, &built.mesh);
        let variant = built.variant.as_ref();
        let mut out: Vec<Box<dyn Constraint>> = Vec::new();
        for (i, c) in self.scene.constraints.iter().enumerate() {
            let field = |f: &str| format!("constraint[{i}].{f}");
            let kind = c.kind.get_ref().as_str();
            let allowed: &[&str] = match kind {
                "spherical" => &["point"],
                "revolute" => &["point", "axis"],
                "tie" => &["to", "vector", "to_vector"],
                "prescribed" => &["vector", "component", "velocity"],
                "distance" => &["point"],
                other => {
                    return self.err(
                        c.kind.span(),
                        format!(
                            "{} = \"{other}\": must be {}",
                            field("kind"),
                            CONSTRAINT_KINDS.join(", ")
                        ),
                    )
                }
            };
            let given = [
                ("point", c.point.is_some()),
                ("axis", c.axis.is_some()),
                ("to", c.to.is_some()),
                ("vector", c.vector.is_some()),
                ("to_vector", c.to_vector.is_some()),
                ("component", c.component.is_some()),
                ("velocity", c.velocity.is_some()),
            ];
            if let Some((name, _)) = given.iter().find(|(n, g)| *g && !allowed.contains(n)) {
                return self.err(
                    c.kind.span(),
                    format!("{}: a {kind} constraint has no field {name}", field("kind")),
                );
            }
            let functional = |v: &Option<Spanned<String>>, name: &str| -> Result<Functional, SceneError> {
                match v {
                    None => Ok(Functional::new(0, 0, 0)),
                    Some(s) => {
                        let list = Spanned::new(s.span(), vec![s.get_ref().clone()]);
                        Ok(self.kinds(&list, variant, &field(name))?[0])
                    }
                }
            };
            let at_span = c.at.span();
            let wrap = |r: Result<Box<dyn Constraint>, String>| {
                r.or_else(|m| self.err(at_span.clone(), format!("constraint[{i}]: {m}")))
            };
            match kind {
                "spherical" => {
                    let nodes = self.node_set(mesh, &c.at, &field("at"))?;
                    if c.point.is_some() && nodes.len() > 1 {
                        return self.err(
                            at_span,
                            format!(
                                "{}: a point for {} nodes (give a single point)",
                                field("point"),
                                nodes.len()
                            ),
                        );
                    }
                    for n in nodes {
                        let p = c.point.unwrap_or(model.node_reference_position(n));
                        out.push(wrap(SphericalJoint::new(model, n, p).map(|j| Box::new(j) as _))?);
                    }
                }
                "revolute" => {
                    let n = self.point(mesh, &c.at, &field("at"))?;
                    let Some(axis) = c.axis else {
                        return self.err(at_span, format!("{} is required", field("axis")));
                    };
                    let p = c.point.unwrap_or(model.node_reference_position(n));
                    out.push(wrap(
                        RevoluteJoint::new(model, n, p, axis).map(|j| Box::new(j) as _),
                    )?);
                }
                "tie" => {
                    let a = self.point(mesh, &c.at, &field("at"))?;
                    let Some(to) = &c.to else {
                        return self.err(at_span, format!("{} is required", field("to")));
                    };
                    let b = self.point(mesh, to, &field("to"))?;
                    let fa = functional(&c.vector, "vector")?;
                    let fb = match &c.to_vector {
                        None => fa,
                        some => functional(some, "to_vector")?,
                    };
                    out.push(wrap(Tie::new(model, (a, fa), (b, fb)).map(|j| Box::new(j) as _))?);
                }
                "prescribed" => {
                    let n = self.point(mesh, &c.at, &field("at"))?;
                    let f = functional(&c.vector, "vector")?;
                    let Some(comp) = &c.component else {
                        return self.err(at_span, format!("{} is required", field("component")));
                    };
                    let list = Spanned::new(comp.span(), vec![comp.get_ref().clone()]);
                    let k = self
                        .components(&list, &field("component"))?
                        .iter()
                        .position(|&b| b)
                        .unwrap_or(0);
                    let v = c.velocity.unwrap_or(0.0);
                    if !v.is_finite() {
                        return self.err(at_span, format!("{} = {v} is not finite", field("velocity")));
                    }
                    let motion = Arc::new(move |t: f64| v * t);
                    out.push(wrap(
                        PrescribedMotion::new(model, n, f, k, motion).map(|j| Box::new(j) as _),
                    )?);
                }
                _ => {
                    let n = self.point(mesh, &c.at, &field("at"))?;
                    let Some(p) = c.point else {
                        return self.err(at_span, format!("{} is required", field("point")));
                    };
                    out.push(wrap(DistanceToPoint::new(model, n, p).map(|j| Box::new(j) as _))?);
                }
            }
        }
        Ok(out)
    }
}
