//! Holonomic constraints `Φ(q, t) = 0` with Lagrange multipliers.
//!
//! A constraint is a few scalar equations over a few global coordinates, written **once**
//! over any dual number ([`ConstraintEquations::equations`]); its Jacobian `Φ_q` and the
//! multiplier-weighted Hessian `Σ_i w_i ∂²Φ_i/∂q²` (the constraint's part of the exact
//! tangent of `Φ_qᵀ λ`) come from forward-mode AD: one [`Dual64`] evaluation per coordinate
//! for `Φ_q`, one [`HyperDual64`] evaluation per coordinate pair for the Hessian (skipped
//! for constraints that declare themselves linear). The equations of motion with
//! constraints are (e.g. Bauchau, *Flexible Multibody Dynamics*, 2011, eq. 12.1)
//!
//! ```text
//! M q̈ + Q(q, q̇) + Φ_qᵀ λ = Q_ext,     Φ(q, t) = 0.
//! ```
//!
//! The library constraints: [`SphericalJoint`] (a node's position held at a point of
//! space), [`RevoluteJoint`] (a spherical joint plus the material line along the hinge axis
//! kept along the axis), [`Tie`] (two nodal vectors equal: position or slope continuity
//! between nodes), [`PrescribedMotion`] (one coordinate follows a function of time) and
//! [`DistanceToPoint`] (a rigid link of fixed length from a node to a point: nonlinear).
//! A [`ConstraintSet`] binds constraints to a model's unknowns.

use crate::interpolation::Functional;
use crate::model::Model;
use crate::scalar::{c, Scalar};
use crate::system::StaticSystem;
use num_dual::{Dual64, HyperDual64};
use std::sync::Arc;

/// Constraint equations written once over any scalar (implement this; [`Constraint`] follows).
pub trait ConstraintEquations: Send + Sync {
    /// What the constraint is, for messages (e.g. `"spherical joint at node 4"`).
    fn name(&self) -> String;
    /// The global coordinates the equations depend on (distinct).
    fn coordinates(&self) -> &[usize];
    /// Number of scalar equations.
    fn n_equations(&self) -> usize;
    /// Whether `Φ` is affine in the coordinates (its Hessian is then zero and not computed).
    fn is_linear(&self) -> bool {
        false
    }
    /// `Φ(x, t)` for the values `x` of [`ConstraintEquations::coordinates`] (overwrites
    /// `phi`, length [`ConstraintEquations::n_equations`]).
    fn equations<D: Scalar>(&self, x: &[D], t: f64, phi: &mut [D]);
}

/// A constraint as solvers see it: values, Jacobian and weighted Hessian by AD of
/// [`ConstraintEquations::equations`] (blanket implementation).
pub trait Constraint: Send + Sync {
    /// See [`ConstraintEquations::name`].
    fn name(&self) -> String;
    /// See [`ConstraintEquations::coordinates`].
    fn coordinates(&self) -> &[usize];
    /// See [`ConstraintEquations::n_equations`].
    fn n_equations(&self) -> usize;
    /// See [`ConstraintEquations::is_linear`].
    fn is_linear(&self) -> bool;
    /// `Φ(x, t)`.
    fn value(&self, x: &[f64], t: f64, phi: &mut [f64]);
    /// `Φ(x, t)` and the Jacobian `∂Φ/∂x`, row-major `n_equations × coordinates().len()`,
    /// column `k` from one evaluation over `Dual64` seeded along `x_k`.
    fn jacobian(&self, x: &[f64], t: f64, phi: &mut [f64], jac: &mut [f64]);
    /// `H = Σ_i w_i ∂²Φ_i/∂x²` (row-major `k × k`, overwritten), entry `(a, b)` from one
    /// [`HyperDual64`] evaluation seeded along `x_a` and `x_b`.
    fn weighted_hessian(&self, x: &[f64], t: f64, w: &[f64], h: &mut [f64]);
}

impl<T: ConstraintEquations> Constraint for T {
    fn name(&self) -> String {
        ConstraintEquations::name(self)
    }
    fn coordinates(&self) -> &[usize] {
        ConstraintEquations::coordinates(self)
    }
    fn n_equations(&self) -> usize {
        ConstraintEquations::n_equations(self)
    }
    fn is_linear(&self) -> bool {
        ConstraintEquations::is_linear(self)
    }
    fn value(&self, x: &[f64], t: f64, phi: &mut [f64]) {
        self.equations(x, t, phi);
    }
    fn jacobian(&self, x: &[f64], t: f64, phi: &mut [f64], jac: &mut [f64]) {
        let k = x.len();
        let m = ConstraintEquations::n_equations(self);
        let mut xd: Vec<Dual64> = x.iter().map(|&v| Dual64::from(v)).collect();
        let mut out = vec![Dual64::from(0.0); m];
        for a in 0..k {
            xd[a].eps = 1.0;
            self.equations(&xd, t, &mut out);
            xd[a].eps = 0.0;
            for i in 0..m {
                jac[i * k + a] = out[i].eps;
            }
        }
        for i in 0..m {
            phi[i] = out[i].re;
        }
        if k == 0 {
            self.equations(x, t, phi);
        }
    }
    fn weighted_hessian(&self, x: &[f64], t: f64, w: &[f64], h: &mut [f64]) {
        let k = x.len();
        h.iter_mut().for_each(|v| *v = 0.0);
        if ConstraintEquations::is_linear(self) {
            return;
        }
        let m = ConstraintEquations::n_equations(self);
        let mut xd: Vec<HyperDual64> = x.iter().map(|&v| HyperDual64::from(v)).collect();
        let mut out = vec![HyperDual64::from(0.0); m];
        for a in 0..k {
            for b in a..k {
                xd[a].eps1 = 1.0;
                xd[b].eps2 = 1.0;
                self.equations(&xd, t, &mut out);
                xd[a].eps1 = 0.0;
                xd[b].eps2 = 0.0;
                let v: f64 = (0..m).map(|i| w[i] * out[i].eps1eps2).sum();
                h[a * k + b] = v;
                h[b * k + a] = v;
            }
        }
    }
}

/// The three global coordinates of the nodal vector `functional` at `node`.
fn vector_coordinates(model: &Model, node: usize, functional: Functional) -> Result<[usize; 3], String> {
    if node >= model.n_nodes() {
        return Err(format!(
            "node {node} does not exist (the model has {} nodes)",
            model.n_nodes()
        ));
    }
    let v = model.vector_index(node, functional).ok_or_else(|| {
        format!(
            "node {node} has no nodal vector {} (the elements attached to it do not use it)",
            functional_name(functional)
        )
    })?;
    Ok([3 * v, 3 * v + 1, 3 * v + 2])
}

/// `r`, `r_x`, `r_xy`, … for messages.
fn functional_name(f: Functional) -> String {
    if (f.dx, f.dy, f.dz) == (0, 0, 0) {
        return "r".into();
    }
    let mut s = String::from("r_");
    for (n, ch) in [(f.dx, 'x'), (f.dy, 'y'), (f.dz, 'z')] {
        for _ in 0..n {
            s.push(ch);
        }
    }
    s
}

fn check_point(what: &str, p: [f64; 3]) -> Result<(), String> {
    if p.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{what} {p:?} is not finite"))
    }
}

/// A spherical joint to ground: the position `r` of a node held at the point `p`,
/// `Φ = r − p` (three equations).
#[derive(Clone, Debug)]
pub struct SphericalJoint {
    node: usize,
    point: [f64; 3],
    coords: [usize; 3],
}

impl SphericalJoint {
    /// The joint holding `node` at `point` (its reference position, for a joint that does
    /// not move the node).
    pub fn new(model: &Model, node: usize, point: [f64; 3]) -> Result<Self, String> {
        check_point("spherical joint point", point)?;
        Ok(Self {
            node,
            point,
            coords: vector_coordinates(model, node, Functional::new(0, 0, 0))?,
        })
    }
}

impl ConstraintEquations for SphericalJoint {
    fn name(&self) -> String {
        format!("spherical joint at node {}", self.node)
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn n_equations(&self) -> usize {
        3
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn equations<D: Scalar>(&self, x: &[D], _t: f64, phi: &mut [D]) {
        for a in 0..3 {
            phi[a] = x[a] - c::<D>(self.point[a]);
        }
    }
}

/// A revolute joint to ground: the node's position held at `p` and the material line
/// through the node along the hinge axis `a` kept along `a`. The derivative of the position
/// along the material direction `a` is `r_a = Σ_k a_k r_{,k}` (the node's slopes `r_x`,
/// `r_y`, `r_z`, gradients with respect to the reference coordinates); with `e₁`, `e₂`
/// completing `a` to an orthonormal basis,
///
/// ```text
/// Φ = [r − p;  r_a · e₁;  r_a · e₂]     (five equations, linear in q).
/// ```
///
/// The body may then rotate about `a` only (the remaining rotations would turn `r_a` away
/// from `a`).
#[derive(Clone, Debug)]
pub struct RevoluteJoint {
    node: usize,
    point: [f64; 3],
    /// `(k, a_k)` of the slopes used.
    slopes: Vec<(usize, f64)>,
    normals: [[f64; 3]; 2],
    coords: Vec<usize>,
}

impl RevoluteJoint {
    /// The joint at `node`, held at `point`, hinged about `axis` (any non-zero length).
    /// The node must carry the slopes along which `axis` has components.
    pub fn new(model: &Model, node: usize, point: [f64; 3], axis: [f64; 3]) -> Result<Self, String> {
        check_point("revolute joint point", point)?;
        check_point("revolute joint axis", axis)?;
        let len = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
        if len == 0.0 || !len.is_finite() {
            return Err(format!(
                "revolute joint at node {node}: axis {axis:?} has no direction"
            ));
        }
        let a = [axis[0] / len, axis[1] / len, axis[2] / len];
        let mut coords = vector_coordinates(model, node, Functional::new(0, 0, 0))?.to_vec();
        let mut slopes = Vec::new();
        for (k, f) in [
            Functional::new(1, 0, 0),
            Functional::new(0, 1, 0),
            Functional::new(0, 0, 1),
        ]
        .into_iter()
        .enumerate()
        {
            if a[k].abs() < 1e-14 {
                continue;
            }
            let v = vector_coordinates(model, node, f).map_err(|e| {
                format!(
                    "revolute joint about {axis:?}: the axis has a component along {}, but {e}",
                    functional_name(f)
                )
            })?;
            slopes.push((k, a[k]));
            coords.extend_from_slice(&v);
        }
        // e₁ ⟂ a: the cross product of a with the coordinate axis least aligned with it.
        let k_min = (0..3)
            .min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs()))
            .unwrap_or(0);
        let mut unit = [0.0; 3];
        unit[k_min] = 1.0;
        let cross = |u: [f64; 3], v: [f64; 3]| {
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
        };
        let e1 = cross(a, unit);
        let n1 = (e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]).sqrt();
        let e1 = [e1[0] / n1, e1[1] / n1, e1[2] / n1];
        let e2 = cross(a, e1);
        Ok(Self {
            node,
            point,
            slopes,
            normals: [e1, e2],
            coords,
        })
    }
}

impl ConstraintEquations for RevoluteJoint {
    fn name(&self) -> String {
        format!("revolute joint at node {}", self.node)
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn n_equations(&self) -> usize {
        5
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn equations<D: Scalar>(&self, x: &[D], _t: f64, phi: &mut [D]) {
        for a in 0..3 {
            phi[a] = x[a] - c::<D>(self.point[a]);
        }
        for (row, e) in self.normals.iter().enumerate() {
            let mut s = D::zero();
            for (j, &(_, ak)) in self.slopes.iter().enumerate() {
                for b in 0..3 {
                    s += x[3 + 3 * j + b] * (ak * e[b]);
                }
            }
            phi[3 + row] = s;
        }
    }
}

/// A tie: two nodal vectors equal, `Φ = q_A − q_B` (three equations), e.g. position or
/// slope continuity between nodes of elements that do not share them (the constraint-based
/// assembly of thesis Section 7). Their reference values must agree.
#[derive(Clone, Debug)]
pub struct Tie {
    a: (usize, Functional),
    b: (usize, Functional),
    coords: [usize; 6],
}

impl Tie {
    /// The tie of nodal vector `functional_a` at `node_a` to `functional_b` at `node_b`.
    pub fn new(
        model: &Model,
        (node_a, functional_a): (usize, Functional),
        (node_b, functional_b): (usize, Functional),
    ) -> Result<Self, String> {
        let ca = vector_coordinates(model, node_a, functional_a)?;
        let cb = vector_coordinates(model, node_b, functional_b)?;
        if ca == cb {
            return Err(format!(
                "tie of {} at node {node_a} to itself",
                functional_name(functional_a)
            ));
        }
        let q0 = model.reference_coordinates();
        let scale = (0..3)
            .map(|k| q0[ca[k]].abs().max(q0[cb[k]].abs()))
            .fold(1.0, f64::max);
        if (0..3).any(|k| (q0[ca[k]] - q0[cb[k]]).abs() > 1e-12 * scale) {
            return Err(format!(
                "tie of {} at node {node_a} to {} at node {node_b}: their reference values differ ({:?} and {:?})",
                functional_name(functional_a),
                functional_name(functional_b),
                [q0[ca[0]], q0[ca[1]], q0[ca[2]]],
                [q0[cb[0]], q0[cb[1]], q0[cb[2]]]
            ));
        }
        Ok(Self {
            a: (node_a, functional_a),
            b: (node_b, functional_b),
            coords: [ca[0], ca[1], ca[2], cb[0], cb[1], cb[2]],
        })
    }
}

impl ConstraintEquations for Tie {
    fn name(&self) -> String {
        format!(
            "tie of {} at node {} to {} at node {}",
            functional_name(self.a.1),
            self.a.0,
            functional_name(self.b.1),
            self.b.0
        )
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn n_equations(&self) -> usize {
        3
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn equations<D: Scalar>(&self, x: &[D], _t: f64, phi: &mut [D]) {
        for a in 0..3 {
            phi[a] = x[a] - x[3 + a];
        }
    }
}

/// A time function `u(t)`.
pub type TimeFunction = Arc<dyn Fn(f64) -> f64 + Send + Sync>;

/// Prescribed motion of one coordinate: `Φ = q − q₀ − u(t)` with `q₀` its reference value.
#[derive(Clone)]
pub struct PrescribedMotion {
    node: usize,
    functional: Functional,
    component: usize,
    reference: f64,
    motion: TimeFunction,
    coords: [usize; 1],
}

impl std::fmt::Debug for PrescribedMotion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&ConstraintEquations::name(self))
    }
}

impl PrescribedMotion {
    /// Component `component` (0, 1, 2) of nodal vector `functional` at `node` follows
    /// `q₀ + motion(t)`.
    pub fn new(
        model: &Model,
        node: usize,
        functional: Functional,
        component: usize,
        motion: TimeFunction,
    ) -> Result<Self, String> {
        if component > 2 {
            return Err(format!(
                "prescribed motion: component {component} must be 0, 1 or 2"
            ));
        }
        let coord = vector_coordinates(model, node, functional)?[component];
        Ok(Self {
            node,
            functional,
            component,
            reference: model.reference_coordinates()[coord],
            motion,
            coords: [coord],
        })
    }
}

impl ConstraintEquations for PrescribedMotion {
    fn name(&self) -> String {
        format!(
            "prescribed motion of {}[{}] at node {}",
            functional_name(self.functional),
            self.component,
            self.node
        )
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn equations<D: Scalar>(&self, x: &[D], t: f64, phi: &mut [D]) {
        phi[0] = x[0] - c::<D>(self.reference + (self.motion)(t));
    }
}

/// A rigid link from a node to a point of space: `|r − p|` stays at its reference value
/// `L`, `Φ = (|r − p|² − L²)/(2L)` (one equation, quadratic in `q`: the nonlinear
/// library constraint, whose Hessian `I/L` enters the tangent).
#[derive(Clone, Debug)]
pub struct DistanceToPoint {
    node: usize,
    point: [f64; 3],
    length: f64,
    coords: [usize; 3],
}

impl DistanceToPoint {
    /// The link from `node` to `point`; its length is their reference distance (non-zero).
    pub fn new(model: &Model, node: usize, point: [f64; 3]) -> Result<Self, String> {
        check_point("distance constraint point", point)?;
        let coords = vector_coordinates(model, node, Functional::new(0, 0, 0))?;
        let q0 = model.reference_coordinates();
        let length = (0..3)
            .map(|k| (q0[coords[k]] - point[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        if length == 0.0 {
            return Err(format!("distance constraint at node {node}: the point is the node's reference position (zero length)"));
        }
        Ok(Self {
            node,
            point,
            length,
            coords,
        })
    }
}

impl ConstraintEquations for DistanceToPoint {
    fn name(&self) -> String {
        format!("distance constraint at node {}", self.node)
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn equations<D: Scalar>(&self, x: &[D], _t: f64, phi: &mut [D]) {
        let mut s = c::<D>(-self.length * self.length);
        for (&xa, &pa) in x.iter().zip(&self.point) {
            let d = xa - c::<D>(pa);
            s += d * d;
        }
        phi[0] = s / (2.0 * self.length);
    }
}

/// Where a constraint's coordinate comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Source {
    Unknown(usize),
    Fixed(f64),
}

/// Constraints bound to a model's unknowns: the stacked equations `Φ(u, t)` (in the
/// order the constraints were given), their Jacobian `Φ_u` on a fixed list of entries and
/// the weighted Hessian on a fixed list of unknown pairs, so a solver can build the
/// pattern of its saddle-point matrix once.
pub struct ConstraintSet {
    constraints: Vec<Box<dyn Constraint>>,
    sources: Vec<Vec<Source>>,
    offsets: Vec<usize>,
    n_equations: usize,
    jacobian_entries: Vec<(usize, usize)>,
    hessian_entries: Vec<(usize, usize)>,
}

impl std::fmt::Debug for ConstraintSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list()
            .entries(self.constraints.iter().map(|c| c.name()))
            .finish()
    }
}

impl ConstraintSet {
    /// No constraints.
    pub fn empty() -> Self {
        Self {
            constraints: Vec::new(),
            sources: Vec::new(),
            offsets: vec![0],
            n_equations: 0,
            jacobian_entries: Vec::new(),
            hessian_entries: Vec::new(),
        }
    }

    /// Binds `constraints` to the unknowns of `model`: fixed and prescribed coordinates
    /// (supports) enter with their values. A constraint none of whose coordinates is an
    /// unknown is refused (it would be a zero row of `Φ_u`), as are repeated coordinates.
    pub fn new(model: &Model, constraints: Vec<Box<dyn Constraint>>) -> Result<Self, String> {
        let mut unknown_of = vec![usize::MAX; model.n_coordinates()];
        for i in 0..model.n_unknowns() {
            if let Some(c) = model.coordinate_of_unknown(i) {
                unknown_of[c] = i;
            }
        }
        let values = model.coordinates(&model.initial_unknowns());
        let mut set = Self::empty();
        for con in constraints {
            let coords = con.coordinates();
            let mut sources = Vec::with_capacity(coords.len());
            for (k, &c) in coords.iter().enumerate() {
                if c >= unknown_of.len() {
                    return Err(format!("{}: coordinate {c} does not exist", con.name()));
                }
                if coords[..k].contains(&c) {
                    return Err(format!("{}: coordinate {c} appears twice", con.name()));
                }
                sources.push(if unknown_of[c] == usize::MAX {
                    Source::Fixed(values[c])
                } else {
                    Source::Unknown(unknown_of[c])
                });
            }
            if !sources.iter().any(|s| matches!(s, Source::Unknown(_))) {
                return Err(format!(
                    "{}: all its coordinates are fixed by supports (remove the support or the constraint)",
                    con.name()
                ));
            }
            let off = set.n_equations;
            for e in 0..con.n_equations() {
                for s in &sources {
                    if let Source::Unknown(i) = s {
                        set.jacobian_entries.push((off + e, *i));
                    }
                }
            }
            if !con.is_linear() {
                for sa in &sources {
                    for sb in &sources {
                        if let (Source::Unknown(i), Source::Unknown(j)) = (sa, sb) {
                            set.hessian_entries.push((*i, *j));
                        }
                    }
                }
            }
            set.n_equations += con.n_equations();
            set.offsets.push(set.n_equations);
            set.sources.push(sources);
            set.constraints.push(con);
        }
        Ok(set)
    }

    /// Whether there are no constraints.
    pub fn is_empty(&self) -> bool {
        self.constraints.is_empty()
    }

    /// Number of stacked equations.
    pub fn n_equations(&self) -> usize {
        self.n_equations
    }

    /// The constraints' names, in order.
    pub fn names(&self) -> Vec<String> {
        self.constraints.iter().map(|c| c.name()).collect()
    }

    /// `(equation, unknown)` of every Jacobian value [`ConstraintSet::jacobian`] writes, in
    /// order (an unknown may appear in several constraints: sum the entries).
    pub fn jacobian_entries(&self) -> &[(usize, usize)] {
        &self.jacobian_entries
    }

    /// `(unknown, unknown)` of every Hessian value [`ConstraintSet::add_weighted_hessian`]
    /// writes, in order (both triangles, nonlinear constraints only).
    pub fn hessian_entries(&self) -> &[(usize, usize)] {
        &self.hessian_entries
    }

    fn arguments(&self, c: usize, u: &[f64]) -> Vec<f64> {
        self.sources[c]
            .iter()
            .map(|s| match s {
                Source::Unknown(i) => u[*i],
                Source::Fixed(v) => *v,
            })
            .collect()
    }

    /// `Φ(u, t)` (overwrites `phi`, length [`ConstraintSet::n_equations`]).
    pub fn values(&self, u: &[f64], t: f64, phi: &mut [f64]) {
        for (c, con) in self.constraints.iter().enumerate() {
            let x = self.arguments(c, u);
            con.value(&x, t, &mut phi[self.offsets[c]..self.offsets[c + 1]]);
        }
    }

    /// `‖Φ(u, t)‖∞`.
    pub fn violation(&self, u: &[f64], t: f64) -> f64 {
        let mut phi = vec![0.0; self.n_equations];
        self.values(u, t, &mut phi);
        phi.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// `Φ(u, t)` and the Jacobian values on [`ConstraintSet::jacobian_entries`].
    pub fn jacobian(&self, u: &[f64], t: f64, phi: &mut [f64], jac: &mut [f64]) {
        let mut p = 0;
        for (c, con) in self.constraints.iter().enumerate() {
            let x = self.arguments(c, u);
            let (k, m) = (x.len(), con.n_equations());
            let mut j = vec![0.0; m * k];
            con.jacobian(&x, t, &mut phi[self.offsets[c]..self.offsets[c + 1]], &mut j);
            for e in 0..m {
                for (a, s) in self.sources[c].iter().enumerate() {
                    if matches!(s, Source::Unknown(_)) {
                        jac[p] = j[e * k + a];
                        p += 1;
                    }
                }
            }
        }
    }

    /// Adds `Σ_i w_i ∂²Φ_i/∂u²` on [`ConstraintSet::hessian_entries`] to `h` (in that
    /// order); `w` has one weight per equation (the multipliers).
    pub fn add_weighted_hessian(&self, u: &[f64], t: f64, w: &[f64], h: &mut [f64]) {
        let mut p = 0;
        for (c, con) in self.constraints.iter().enumerate() {
            if con.is_linear() {
                continue;
            }
            let x = self.arguments(c, u);
            let k = x.len();
            let mut hc = vec![0.0; k * k];
            con.weighted_hessian(&x, t, &w[self.offsets[c]..self.offsets[c + 1]], &mut hc);
            for (a, sa) in self.sources[c].iter().enumerate() {
                for (b, sb) in self.sources[c].iter().enumerate() {
                    if matches!(sa, Source::Unknown(_)) && matches!(sb, Source::Unknown(_)) {
                        h[p] += hc[a * k + b];
                        p += 1;
                    }
                }
            }
        }
    }

    /// The path curvature `c_i = vᵀ (∂²Φ_i/∂u²) v` of every equation (overwrites `c`): the
    /// acceleration-level constraint is `Φ_u a = −c` (for constraints without explicit
    /// time dependence).
    pub fn curvature(&self, u: &[f64], v: &[f64], t: f64, out: &mut [f64]) {
        out.iter_mut().for_each(|x| *x = 0.0);
        for (c, con) in self.constraints.iter().enumerate() {
            if con.is_linear() {
                continue;
            }
            let x = self.arguments(c, u);
            let xv: Vec<f64> = self.sources[c]
                .iter()
                .map(|s| match s {
                    Source::Unknown(i) => v[*i],
                    Source::Fixed(_) => 0.0,
                })
                .collect();
            let (k, m) = (x.len(), con.n_equations());
            let mut hc = vec![0.0; k * k];
            let mut w = vec![0.0; m];
            for e in 0..m {
                w.iter_mut().for_each(|x| *x = 0.0);
                w[e] = 1.0;
                con.weighted_hessian(&x, t, &w, &mut hc);
                out[self.offsets[c] + e] = (0..k)
                    .map(|a| xv[a] * (0..k).map(|b| hc[a * k + b] * xv[b]).sum::<f64>())
                    .sum();
            }
        }
    }

    /// `g += Φ_uᵀ λ` from Jacobian values on [`ConstraintSet::jacobian_entries`].
    pub fn add_transpose_product(&self, jac: &[f64], lambda: &[f64], g: &mut [f64]) {
        for (&(e, i), v) in self.jacobian_entries.iter().zip(jac) {
            g[i] += v * lambda[e];
        }
    }
}
