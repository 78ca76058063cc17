//! Assembled models: nodes with named vector coordinates, elements, supports and loads.
//!
//! A node carries exactly the nodal vectors (coordinate kinds `r`, `r_x`, `r_y`, `r_xy`,
//! `r_z`, ...) that the elements attached to it use, no more. Neighbouring elements share a
//! nodal vector when they declare the same functional at the same node; their reference
//! values must agree (checked on build). Fixed and prescribed coordinates are eliminated:
//! the unknowns are the remaining coordinates, numbered in node order. The tangent's
//! sparsity pattern is built once, when first asked for (a model that is only checked, or
//! only evaluated for forces, never holds it).
//!
//! Supports in a local frame (symmetry planes, skew rollers, rigid diaphragms;
//! [`crate::local_supports`]) change the unknowns of the nodal vectors they hold: such a
//! vector's three coordinates `3v + a` are its components `t_v = R q_v` in its frame `R`
//! ([`Model::vector_frame`]), fixed or free like any other, and its element forces and
//! tangent blocks are carried over exactly (`R f`, `R K Rᵀ`) when they are scattered.
//!
//! Assembly evaluates elements in parallel (rayon) in batches, then scatters each batch in
//! parallel over ranges of rows, each range receiving the elements' contributions in element
//! order, so the result is bit-identical for any thread count.
//! A model holds no mass matrix, velocities or accelerations: a static analysis needs
//! none, and dynamic solvers build them from [`Element::scalar_mass_matrix`] themselves.

use crate::element::{Element, ElementLoad};
use crate::interpolation::Functional;
use crate::load::ConfigurationLoad;
use crate::local_supports::{
    reduce_constraints, symmetry_directions, DirectionConstraint, LocalFrame, ReducedConstraints,
};
use crate::system::{AssemblyTimings, SparsityPattern, StaticSystem, SystemError};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

/// Element mass matrices built so far in this process ([`Element::scalar_mass_matrix`]
/// calls by [`crate::system::InertialSystem::mass_values`] and [`Model::momentum`]).
static MASS_MATRICES_BUILT: AtomicUsize = AtomicUsize::new(0);

/// How many element mass matrices models have built in this process: a static analysis
/// builds none (issue 13: a static scene allocates no mass matrix), so the count stays
/// unchanged across a static run.
pub fn mass_matrices_built() -> usize {
    MASS_MATRICES_BUILT.load(Ordering::Relaxed)
}

/// A global nodal vector: a functional at a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct NodalVector {
    /// Global node index.
    pub node: usize,
    /// The derivative orders `(dx, dy, dz)` of the nodal functional (`(0, 0, 0)`: `r`).
    pub functional: (u8, u8, u8),
}

impl NodalVector {
    /// The nodal functional.
    pub fn functional(&self) -> Functional {
        Functional::new(self.functional.0, self.functional.1, self.functional.2)
    }
}

/// A configuration-dependent load and the global coordinates it acts on.
struct ModelLoad {
    load: Box<dyn ConfigurationLoad>,
    coords: Vec<usize>,
}

struct ModelElement {
    element: Box<dyn Element>,
    /// Global coordinate index of each element coordinate.
    coords: Vec<usize>,
    /// The element's nodal vectors (index `k`: coordinates `3k..3k + 3`) whose unknowns are
    /// components in a local frame (empty for most elements).
    frames: Vec<(usize, LocalFrame)>,
}

/// An element evaluation of [`Model::assemble_with`]: from the element's index, the element
/// and its coordinates, its forces and (if asked) its tangent; returns its energy.
type ElementEvaluation<'a> = dyn Fn(
        usize,
        &ModelElement,
        &[f64],
        &mut [f64],
        Option<&mut [f64]>,
    ) -> Result<f64, crate::element::ElementError>
    + Sync
    + 'a;

/// A configuration-dependent load and the nodal vectors it acts on, before numbering.
type PendingLoad = (Vec<(usize, Functional)>, Box<dyn ConfigurationLoad>);

/// Carry an element's forces (and tangent, `n × n` row-major) from global components to
/// the local components of its nodal vectors with a frame: `f_k ← R f_k`, `K ← T K Tᵀ` with
/// `T` block-diagonal (`R` at those vectors, `I` elsewhere).
fn to_local_components(frames: &[(usize, LocalFrame)], n: usize, f: &mut [f64], k: Option<&mut [f64]>) {
    let local = |fr: &LocalFrame, x: [f64; 3]| fr.to_local(&Vector3::from(x));
    for (v, fr) in frames {
        let t = local(fr, [f[3 * v], f[3 * v + 1], f[3 * v + 2]]);
        f[3 * v..3 * v + 3].copy_from_slice(t.as_slice());
    }
    if let Some(k) = k {
        for (v, fr) in frames {
            for j in 0..n {
                let t = local(fr, [0, 1, 2].map(|a| k[(3 * v + a) * n + j]));
                for a in 0..3 {
                    k[(3 * v + a) * n + j] = t[a];
                }
            }
            for i in 0..n {
                let row = &mut k[i * n + 3 * v..i * n + 3 * v + 3];
                let t = local(fr, [row[0], row[1], row[2]]);
                row.copy_from_slice(t.as_slice());
            }
        }
    }
}

/// A constraint `direction · q_v` at (node, functional), at the reference value where `None`.
type LocalConstraint = (usize, Functional, Vector3<f64>, Option<f64>);

/// A symmetry plane's unit normal at (node, functional).
type SymmetryPlane = (usize, Functional, Vector3<f64>);

/// Builds a [`Model`].
#[derive(Default)]
pub struct ModelBuilder {
    nodes: Vec<[f64; 3]>,
    elements: Vec<(Box<dyn Element>, Vec<usize>)>,
    fixed: Vec<(usize, Functional, [bool; 3])>,
    prescribed: Vec<(usize, Functional, usize, f64)>,
    /// `direction · q_v` fixed (at the reference value where `None`).
    local_constraints: Vec<LocalConstraint>,
    symmetry_planes: Vec<SymmetryPlane>,
    nodal_forces: Vec<(usize, Functional, Vector3<f64>)>,
    element_loads: Vec<(usize, ElementLoad)>,
    dead_element_loads: Vec<(usize, ElementLoad)>,
    configuration_loads: Vec<PendingLoad>,
}

impl ModelBuilder {
    /// An empty model.
    pub fn new() -> Self {
        Self::default()
    }

    /// Add a node at its reference position; returns its index.
    pub fn add_node(&mut self, position: [f64; 3]) -> usize {
        self.nodes.push(position);
        self.nodes.len() - 1
    }

    /// Add an element on the given nodes (one per element node, in the element's order).
    pub fn add_element(&mut self, element: Box<dyn Element>, nodes: Vec<usize>) -> usize {
        self.elements.push((element, nodes));
        self.elements.len() - 1
    }

    /// Fix components of a nodal vector at their reference values.
    pub fn fix(&mut self, node: usize, functional: Functional, components: [bool; 3]) {
        self.fixed.push((node, functional, components));
    }

    /// Prescribe one component of a nodal vector (its value, not a displacement).
    pub fn prescribe(&mut self, node: usize, functional: Functional, component: usize, value: f64) {
        self.prescribed.push((node, functional, component, value));
    }

    /// Fix components of a nodal vector in a local frame at their reference values: the
    /// components along the frame's axes `a` with `components[a]` (a skew roller, a rigid
    /// diaphragm in a plane that is not a coordinate plane; [`crate::local_supports`]).
    pub fn fix_in_frame(
        &mut self,
        node: usize,
        functional: Functional,
        frame: &LocalFrame,
        components: [bool; 3],
    ) {
        for (axis, _) in frame.axes().iter().zip(components).filter(|(_, c)| *c) {
            self.local_constraints.push((node, functional, *axis, None));
        }
    }

    /// Prescribe the component along axis `component` of a local frame of a nodal vector
    /// (its value, not a displacement).
    pub fn prescribe_in_frame(
        &mut self,
        node: usize,
        functional: Functional,
        frame: &LocalFrame,
        component: usize,
        value: f64,
    ) {
        let axis = frame
            .axes()
            .get(component)
            .copied()
            .unwrap_or(Vector3::new(f64::NAN, 0.0, 0.0));
        self.local_constraints.push((node, functional, axis, Some(value)));
    }

    /// Hold a nodal vector as a symmetry plane of unit normal `normal` through the node
    /// asks ([`crate::local_supports::symmetry_directions`]): its normal component when it
    /// lies in the plane (`r`, slopes along the plane, a director in it), its in-plane
    /// components when it crosses the plane (the slope across it), at their reference values.
    pub fn symmetry_plane(&mut self, node: usize, functional: Functional, normal: Vector3<f64>) {
        self.symmetry_planes.push((node, functional, normal));
    }

    /// Whether a support added so far fixes component `component` of a nodal vector.
    pub fn is_fixed(&self, node: usize, functional: Functional, component: usize) -> bool {
        self.fixed
            .iter()
            .any(|(n, f, c)| *n == node && *f == functional && c[component])
            || self
                .prescribed
                .iter()
                .any(|(n, f, c, _)| *n == node && *f == functional && *c == component)
    }

    /// A force on the position of a node, scaled by the load factor.
    pub fn add_nodal_force(&mut self, node: usize, force: Vector3<f64>) {
        self.nodal_forces.push((node, Functional::new(0, 0, 0), force));
    }

    /// A generalized force on any nodal vector (the work conjugate of that vector, e.g. of
    /// a slope for a moment), scaled by the load factor.
    pub fn add_generalized_force(&mut self, node: usize, functional: Functional, force: Vector3<f64>) {
        self.nodal_forces.push((node, functional, force));
    }

    /// An element load, scaled by the load factor.
    pub fn add_element_load(&mut self, element: usize, load: ElementLoad) {
        self.element_loads.push((element, load));
    }

    /// An element load applied in full at every load factor (e.g. self weight).
    pub fn add_dead_element_load(&mut self, element: usize, load: ElementLoad) {
        self.dead_element_loads.push((element, load));
    }

    /// A configuration-dependent load ([`ConfigurationLoad`], e.g. a large-rotation moment)
    /// acting on the nodal vectors `vectors` (its coordinates `x`, three per vector, in this
    /// order), scaled by the load factor.
    pub fn add_configuration_load(
        &mut self,
        vectors: Vec<(usize, Functional)>,
        load: Box<dyn ConfigurationLoad>,
    ) {
        self.configuration_loads.push((vectors, load));
    }

    /// Assemble the model: nodal vectors, dof map, loads, sparsity pattern.
    pub fn build(self) -> Result<Model, String> {
        let n_nodes = self.nodes.len();
        // Nodal vectors used by the elements, numbered in (node, functional) order.
        let mut vectors: Vec<NodalVector> =
            Vec::with_capacity(self.elements.iter().map(|(el, _)| el.dofs().len()).sum());
        for (e, (el, nodes)) in self.elements.iter().enumerate() {
            if nodes.len() != el.n_nodes() {
                return Err(format!(
                    "element {e} ({}) has {} nodes, {} given",
                    el.name(),
                    el.n_nodes(),
                    nodes.len()
                ));
            }
            for d in el.dofs() {
                let node = nodes[d.node];
                if node >= n_nodes {
                    return Err(format!(
                        "element {e} refers to node {node}, but the model has {n_nodes} nodes"
                    ));
                }
                let f = d.functional;
                vectors.push(NodalVector {
                    node,
                    functional: (f.dx, f.dy, f.dz),
                });
            }
        }
        vectors.sort_unstable();
        vectors.dedup();
        vectors.shrink_to_fit();
        // The vectors of node `n` are `vectors[node_start[n]..node_start[n + 1]]`.
        let mut node_start = vec![0usize; n_nodes + 1];
        for v in &vectors {
            node_start[v.node + 1] += 1;
        }
        for n in 0..n_nodes {
            node_start[n + 1] += node_start[n];
        }
        let index_of = |node: usize, f: Functional| -> Option<usize> {
            let (start, end) = (node_start[node], node_start[node + 1]);
            vectors[start..end]
                .iter()
                .position(|v| v.functional == (f.dx, f.dy, f.dz))
                .map(|k| start + k)
        };
        let n_coords = 3 * vectors.len();
        // Reference coordinates, checked for agreement between elements.
        let mut q_ref = vec![f64::NAN; n_coords];
        let mut owner = vec![usize::MAX; vectors.len()];
        let mut elements = Vec::with_capacity(self.elements.len());
        for (e, (el, nodes)) in self.elements.into_iter().enumerate() {
            let q0 = el.reference_coordinates();
            let mut coords = Vec::with_capacity(el.n_dof());
            for (k, d) in el.dofs().iter().enumerate() {
                let f = d.functional;
                let v = index_of(nodes[d.node], f)
                    .unwrap_or_else(|| unreachable!("every element vector is numbered"));
                let scale = q0[3 * k..3 * k + 3].iter().fold(1.0f64, |m, x| m.max(x.abs()));
                for a in 0..3 {
                    let c = 3 * v + a;
                    if owner[v] == usize::MAX {
                        q_ref[c] = q0[3 * k + a];
                    } else if (q_ref[c] - q0[3 * k + a]).abs() > 1e-9 * scale {
                        return Err(format!(
                            "elements {} and {e} disagree on the reference value of {} at node {} \
                             ({} vs {}): neighbouring elements must share nodal positions and slopes \
                             (slopes are derivatives along the element axes, so non-rectangular \
                             neighbours need consistent parametrizations)",
                            owner[v],
                            f.name(),
                            nodes[d.node],
                            q_ref[c],
                            q0[3 * k + a]
                        ));
                    }
                    coords.push(c);
                }
                if owner[v] == usize::MAX {
                    owner[v] = e;
                }
            }
            elements.push(ModelElement {
                element: el,
                coords,
                frames: Vec::new(),
            });
        }
        let find_vector = |node: usize, f: Functional, what: &str| -> Result<usize, String> {
            if node >= n_nodes {
                return Err(format!(
                    "{what}: node {node} does not exist (the model has {n_nodes} nodes)"
                ));
            }
            index_of(node, f).ok_or_else(|| {
                let kinds: Vec<String> = vectors
                    .iter()
                    .filter(|v| v.node == node)
                    .map(|v| v.functional().name())
                    .collect();
                format!(
                    "{what}: node {node} has no coordinate {} (its elements use {})",
                    f.name(),
                    kinds.join(", ")
                )
            })
        };
        // Fixed and prescribed coordinates.
        let mut fixed = vec![false; n_coords];
        let mut values = q_ref.clone();
        for (node, f, comps) in &self.fixed {
            let v = find_vector(*node, *f, "support")?;
            for a in 0..3 {
                if comps[a] {
                    fixed[3 * v + a] = true;
                }
            }
        }
        for (node, f, comp, value) in &self.prescribed {
            let v = find_vector(*node, *f, "prescribed coordinate")?;
            if *comp > 2 || !value.is_finite() {
                return Err(format!(
                    "prescribed coordinate: component {comp} = {value} is invalid"
                ));
            }
            fixed[3 * v + comp] = true;
            values[3 * v + comp] = *value;
        }
        let vector_frames = Self::local_frames(
            (&self.local_constraints, &self.symmetry_planes),
            &vectors,
            &q_ref,
            &find_vector,
            (&mut fixed, &mut values),
        )?;
        if !vector_frames.is_empty() {
            for me in &mut elements {
                for k in 0..me.coords.len() / 3 {
                    let v = me.coords[3 * k] / 3;
                    if let Ok(i) = vector_frames.binary_search_by_key(&v, |(w, _)| *w) {
                        me.frames.push((k, vector_frames[i].1));
                    }
                }
            }
        }
        let mut unknown_of = vec![usize::MAX; n_coords];
        let mut coord_of_unknown = Vec::new();
        for c in 0..n_coords {
            if !fixed[c] {
                unknown_of[c] = coord_of_unknown.len();
                coord_of_unknown.push(c);
            }
        }
        // External loads.
        let mut f_ext = vec![0.0; n_coords];
        let mut f_dead = vec![0.0; n_coords];
        for (node, f, force) in &self.nodal_forces {
            let v = find_vector(*node, *f, "nodal force")?;
            if !force.iter().all(|x| x.is_finite()) {
                return Err(format!(
                    "nodal force on {} at node {node} is not finite",
                    f.name()
                ));
            }
            let mut on_free = false;
            let local = match vector_frames.binary_search_by_key(&v, |(w, _)| *w) {
                Ok(i) => vector_frames[i].1.to_local(force),
                Err(_) => *force,
            };
            for a in 0..3 {
                f_ext[3 * v + a] += force[a];
                on_free |= local[a] != 0.0 && !fixed[3 * v + a];
            }
            if !on_free && force.norm() > 0.0 {
                return Err(format!(
                    "nodal force {:?} on {} at node {node} acts only on fixed coordinates: it would do no \
                     work and only appear as a reaction",
                    force.as_slice(),
                    f.name()
                ));
            }
        }
        for (list, target) in [
            (&self.element_loads, &mut f_ext),
            (&self.dead_element_loads, &mut f_dead),
        ] {
            for (e, load) in list {
                let me = elements
                    .get(*e)
                    .ok_or_else(|| format!("element load on element {e}, which does not exist"))?;
                let fe = me.element.generalized_force(load);
                for (k, c) in me.coords.iter().enumerate() {
                    target[*c] += fe[k];
                }
            }
        }
        // Configuration-dependent loads: their coordinates, and their forces at the
        // reference (for the load norm and the check that they do work).
        let mut f_ref = f_ext.clone();
        let mut loads = Vec::with_capacity(self.configuration_loads.len());
        for (vectors, load) in self.configuration_loads {
            let what = load.describe();
            let mut coords = Vec::with_capacity(3 * vectors.len());
            for (node, f) in &vectors {
                let v = find_vector(*node, *f, &what)?;
                coords.extend([3 * v, 3 * v + 1, 3 * v + 2]);
            }
            if coords.len() != load.n_coordinates() {
                return Err(format!(
                    "{what}: acts on {} coordinates, {} given",
                    load.n_coordinates(),
                    coords.len()
                ));
            }
            let x: Vec<f64> = coords.iter().map(|c| values[*c]).collect();
            let mut fl = vec![0.0; x.len()];
            load.force(&x, &mut fl)
                .map_err(|m| format!("{what} at the reference: {m}"))?;
            if fl.iter().zip(&coords).all(|(f, c)| *f == 0.0 || fixed[*c]) && fl.iter().any(|f| *f != 0.0) {
                return Err(format!(
                    "{what} acts only on fixed coordinates: it would do no work and only appear as a reaction"
                ));
            }
            for (f, c) in fl.iter().zip(&coords) {
                f_ref[*c] += f;
            }
            if let Some(c) = coords
                .iter()
                .find(|c| vector_frames.iter().any(|(v, _)| *v == **c / 3))
            {
                return Err(format!(
                    "{what}: acts on nodal vector {} whose support is in a local frame; \
                     configuration-dependent loads on such vectors are not supported",
                    c / 3
                ));
            }
            loads.push(ModelLoad { load, coords });
        }
        // The loads on the unknowns (local components where a vector has a frame).
        let on_unknowns = |f: &[f64]| -> Vec<f64> {
            let mut t = f.to_vec();
            to_local_in_place(&vector_frames, &mut t);
            coord_of_unknown.iter().map(|c| t[*c]).collect()
        };
        let (load_unknowns, dead_unknowns) = (on_unknowns(&f_ext), on_unknowns(&f_dead));
        let load_norm = on_unknowns(&f_ref).iter().map(|f| f * f).sum::<f64>().sqrt();
        Ok(Model {
            nodes: self.nodes,
            elements,
            vectors,
            q_ref,
            values,
            unknown_of,
            coord_of_unknown,
            f_ext,
            f_dead,
            loads,
            load_unknowns,
            dead_unknowns,
            vector_frames,
            pattern: OnceLock::new(),
            load_norm,
        })
    }

    /// The local frames of the nodal vectors held by [`ModelBuilder::fix_in_frame`],
    /// [`ModelBuilder::prescribe_in_frame`] or [`ModelBuilder::symmetry_plane`]: every
    /// constraint on such a vector (its global supports included) reduced to an orthonormal
    /// set ([`reduce_constraints`]); `fixed` and `values` are updated (local components where
    /// a frame results). Sorted by vector.
    fn local_frames(
        (local_constraints, symmetry_planes): (&[LocalConstraint], &[SymmetryPlane]),
        vectors: &[NodalVector],
        q_ref: &[f64],
        find_vector: &dyn Fn(usize, Functional, &str) -> Result<usize, String>,
        (fixed, values): (&mut [bool], &mut [f64]),
    ) -> Result<Vec<(usize, LocalFrame)>, String> {
        let reference = |v: usize| Vector3::new(q_ref[3 * v], q_ref[3 * v + 1], q_ref[3 * v + 2]);
        let mut local: BTreeMap<usize, Vec<DirectionConstraint>> = BTreeMap::new();
        for (node, f, direction, value) in local_constraints {
            let v = find_vector(*node, *f, "support in a local frame")?;
            if !(direction.iter().all(|x| x.is_finite()) && value.is_none_or(f64::is_finite)) {
                return Err(format!(
                    "support in a local frame at node {node}, {}: the component or its value is invalid",
                    f.name()
                ));
            }
            let value = value.unwrap_or_else(|| direction.dot(&reference(v)));
            local.entry(v).or_default().push(DirectionConstraint {
                direction: *direction,
                value,
            });
        }
        for (node, f, normal) in symmetry_planes {
            let v = find_vector(*node, *f, "symmetry plane")?;
            let start = vectors.partition_point(|w| w.node < *node);
            let end = vectors.partition_point(|w| w.node <= *node);
            let at_node: Vec<(Functional, Vector3<f64>)> = (start..end)
                .map(|w| (vectors[w].functional(), reference(w)))
                .collect();
            let directions = symmetry_directions(*f, &at_node, normal)
                .map_err(|m| format!("symmetry plane at node {node}: {m}"))?;
            local.entry(v).or_default().extend(directions);
        }
        let mut frames = Vec::new();
        for (v, list) in local {
            let mut all: Vec<DirectionConstraint> = (0..3)
                .filter(|&a| fixed[3 * v + a])
                .map(|a| {
                    let mut e = Vector3::zeros();
                    e[a] = 1.0;
                    DirectionConstraint {
                        direction: e,
                        value: values[3 * v + a],
                    }
                })
                .collect();
            all.extend(list);
            let g = reference(v);
            let name = || format!("node {}, {}", vectors[v].node, vectors[v].functional().name());
            match reduce_constraints(&all, g.norm()).map_err(|m| format!("{}: {m}", name()))? {
                ReducedConstraints::Global(held) => {
                    for (a, x) in held.iter().enumerate() {
                        fixed[3 * v + a] = x.is_some();
                        values[3 * v + a] = x.unwrap_or(g[a]);
                    }
                }
                ReducedConstraints::Frame { frame, fixed: beta } => {
                    let t = frame.to_local(&g);
                    for a in 0..3 {
                        fixed[3 * v + a] = a < beta.len();
                        values[3 * v + a] = beta.get(a).copied().unwrap_or(t[a]);
                    }
                    frames.push((v, frame));
                }
            }
        }
        Ok(frames)
    }
}

/// Global coordinates → local components at the vectors with a frame, in place.
fn to_local_in_place(frames: &[(usize, LocalFrame)], q: &mut [f64]) {
    for (v, fr) in frames {
        let t = fr.to_local(&Vector3::new(q[3 * v], q[3 * v + 1], q[3 * v + 2]));
        q[3 * v..3 * v + 3].copy_from_slice(t.as_slice());
    }
}

/// The tangent's pattern: unknowns `i` and `j` are coupled when an element (or a
/// configuration-dependent load) holds both: `cliques` lists the global coordinates of
/// each. Built row by row from the cliques of each coordinate with a marker array, so no
/// temporary holds more than the final pattern.
fn build_pattern(
    elements: &[&[usize]],
    unknown_of: &[usize],
    coord_of_unknown: &[usize],
    n_coords: usize,
) -> SparsityPattern {
    let n = coord_of_unknown.len();
    let mut elements_of: Vec<Vec<usize>> = vec![Vec::new(); n_coords];
    for (e, coords) in elements.iter().enumerate() {
        for &c in coords.iter() {
            elements_of[c].push(e);
        }
    }
    let mut mark = vec![usize::MAX; n];
    let mut row_ptr = Vec::with_capacity(n + 1);
    let mut col_idx = Vec::new();
    row_ptr.push(0);
    let mut row = Vec::new();
    for (i, &c) in coord_of_unknown.iter().enumerate() {
        row.clear();
        for &e in &elements_of[c] {
            for &cc in elements[e].iter() {
                let u = unknown_of[cc];
                if u != usize::MAX && mark[u] != i {
                    mark[u] = i;
                    row.push(u);
                }
            }
        }
        row.sort_unstable();
        col_idx.extend_from_slice(&row);
        row_ptr.push(col_idx.len());
    }
    SparsityPattern { n, row_ptr, col_idx }
}

/// An assembled model (see the module docs).
pub struct Model {
    nodes: Vec<[f64; 3]>,
    elements: Vec<ModelElement>,
    vectors: Vec<NodalVector>,
    q_ref: Vec<f64>,
    /// Values of fixed/prescribed coordinates (reference values elsewhere).
    values: Vec<f64>,
    unknown_of: Vec<usize>,
    coord_of_unknown: Vec<usize>,
    f_ext: Vec<f64>,
    f_dead: Vec<f64>,
    loads: Vec<ModelLoad>,
    /// `f_ext` and `f_dead` on the unknowns (local components at vectors with a frame).
    load_unknowns: Vec<f64>,
    dead_unknowns: Vec<f64>,
    /// The nodal vectors whose coordinates are local components, sorted by vector.
    vector_frames: Vec<(usize, LocalFrame)>,
    /// The tangent's pattern, built on first use ([`Model::pattern`]).
    pattern: OnceLock<ScatterPattern>,
    load_norm: f64,
}

/// Elements evaluated together before they are scattered.
const BATCH: usize = 256;

/// The evaluated elements of one batch: per element its coordinates, forces and tangent,
/// `stride` values apart in `buffer`.
struct Batch<'a> {
    buffer: &'a [f64],
    stride: usize,
    max_n: usize,
    elements: &'a [ModelElement],
}

/// The rows `first .. first + r.len()` of the residual and of the tangent's values (which
/// start at position `k_offset` of the whole value array): the part of the global system
/// one thread adds to during a scatter.
struct RowPart<'a> {
    first: usize,
    r: &'a mut [f64],
    k: Option<&'a mut [f64]>,
    k_offset: usize,
}

/// Row boundaries `0 ≤ lo = b₁ < … < b_T = hi ≤ n`, framed by `0` and `n`, of `parts` row
/// ranges of `lo .. hi` (the rows one batch of elements touches) with about equal numbers of
/// tangent entries (equal numbers of rows without a tangent). A batch of consecutive
/// elements of a structured mesh touches a narrow band of rows, so the band is what is
/// split between threads, not the whole system.
fn row_partition(
    n: usize,
    band: std::ops::Range<usize>,
    pattern: Option<&SparsityPattern>,
    parts: usize,
) -> Vec<usize> {
    let (lo, hi) = (band.start.min(n), band.end.min(n));
    let mut bounds = vec![0];
    if lo > 0 {
        bounds.push(lo);
    }
    for t in 1..parts {
        let b = match pattern {
            Some(p) => {
                let (from, to) = (p.row_ptr[lo], p.row_ptr[hi]);
                let target = from + t * (to - from) / parts;
                p.row_ptr.partition_point(|&x| x < target).min(hi)
            }
            None => lo + t * (hi - lo) / parts,
        };
        if b > *bounds.last().unwrap_or(&0) && b < hi {
            bounds.push(b);
        }
    }
    if hi > *bounds.last().unwrap_or(&0) {
        bounds.push(hi);
    }
    if n > hi {
        bounds.push(n);
    }
    bounds
}

/// The rows `lo .. hi` the elements' unknowns occupy (empty if they have none).
fn row_band(elements: &[ModelElement], unknown_of: &[usize]) -> std::ops::Range<usize> {
    let (mut lo, mut hi) = (usize::MAX, 0);
    for me in elements {
        for c in &me.coords {
            let u = unknown_of[*c];
            if u != usize::MAX {
                lo = lo.min(u);
                hi = hi.max(u + 1);
            }
        }
    }
    if lo > hi {
        0..0
    } else {
        lo..hi
    }
}

/// `r` and the tangent values cut at the row boundaries `rows`.
fn split_rows<'a>(
    mut r: &'a mut [f64],
    mut k: Option<(&'a mut [f64], &SparsityPattern)>,
    rows: &[usize],
) -> Vec<RowPart<'a>> {
    let mut parts = Vec::with_capacity(rows.len());
    for w in rows.windows(2) {
        let (r_part, r_rest) = std::mem::take(&mut r).split_at_mut(w[1] - w[0]);
        r = r_rest;
        let (k_part, k_offset) = match k.take() {
            Some((values, pattern)) => {
                let (from, to) = (pattern.row_ptr[w[0]], pattern.row_ptr[w[1]]);
                let (part, rest) = values.split_at_mut(to - from);
                k = Some((rest, pattern));
                (Some(part), from)
            }
            None => (None, 0),
        };
        parts.push(RowPart {
            first: w[0],
            r: r_part,
            k: k_part,
            k_offset,
        });
    }
    parts
}

/// The tangent's pattern and, for every row, the first row of the run of consecutive rows
/// with the same column set as it (a node's unknowns: see [`identical_row_runs`]).
struct ScatterPattern {
    pattern: SparsityPattern,
    run_start: Vec<usize>,
}

/// For every row `i` of `p`, the first row of the maximal run of consecutive rows with the
/// same column set as row `i`. Every element that holds one of a node's unknowns holds
/// them all, so the rows of a node's free unknowns form one run: a column has the same
/// position within each of them, and a scatter finds it once per node instead of once per
/// row (George & Liu's indistinguishable nodes, as in the fill-reducing ordering).
fn identical_row_runs(p: &SparsityPattern) -> Vec<usize> {
    let row = |i: usize| &p.col_idx[p.row_ptr[i]..p.row_ptr[i + 1]];
    let mut start = Vec::with_capacity(p.n);
    for i in 0..p.n {
        let first = if i > 0 && row(i) == row(i - 1) {
            start[i - 1]
        } else {
            i
        };
        start.push(first);
    }
    start
}

/// The maximal runs `(b, len, u)` of an element's local coordinates `b .. b + len` whose
/// unknowns are the consecutive `u .. u + len` (fixed coordinates, with no unknown, end a
/// run and belong to none). The pattern holds every pair of an element's unknowns and is
/// sorted, so a run's columns are contiguous in every row the element touches.
fn unknown_runs(unknowns: &[usize], runs: &mut Vec<(usize, usize, usize)>) {
    runs.clear();
    for (b, &u) in unknowns.iter().enumerate() {
        if u == usize::MAX {
            continue;
        }
        match runs.last_mut() {
            Some((b0, len, u0)) if *b0 + *len == b && *u0 + *len == u => *len += 1,
            _ => runs.push((b, 1, u)),
        }
    }
}

impl Batch<'_> {
    /// Add the batch's forces and tangents to the rows of `part`, element by element in
    /// the batch's order: every entry receives its contributions in the order of a
    /// sequential scatter, so the sums are bit-identical for any number of parts.
    ///
    /// An element row adds its tangent run by run ([`unknown_runs`]): the position of a
    /// run's first column is searched in the first row of a run of identical rows and
    /// reused for the others ([`identical_row_runs`]), and the run is added as one
    /// contiguous slice.
    fn scatter(&self, part: &mut RowPart<'_>, unknown_of: &[usize], pattern: Option<&ScatterPattern>) {
        let rows = part.first..part.first + part.r.len();
        let mut unknowns = Vec::with_capacity(self.max_n);
        let mut runs = Vec::new();
        let mut positions = Vec::new();
        for (offset, me) in self.elements.iter().enumerate() {
            let chunk = &self.buffer[offset * self.stride..(offset + 1) * self.stride];
            let fe = &chunk[self.max_n..2 * self.max_n];
            let ke = &chunk[2 * self.max_n..];
            let n = me.coords.len();
            unknowns.clear();
            unknowns.extend(me.coords.iter().map(|c| unknown_of[*c]));
            if !unknowns.iter().any(|u| rows.contains(u)) {
                continue;
            }
            unknown_runs(&unknowns, &mut runs);
            // The row of the identical-row run the positions were found in.
            let mut positions_of = usize::MAX;
            for (a, &ua) in unknowns.iter().enumerate() {
                if !rows.contains(&ua) {
                    continue;
                }
                part.r[ua - part.first] += fe[a];
                let (Some(k), Some(sp)) = (part.k.as_deref_mut(), pattern) else {
                    continue;
                };
                let p = &sp.pattern;
                let first = sp.run_start[ua];
                if first != positions_of {
                    let row = &p.col_idx[p.row_ptr[first]..p.row_ptr[first + 1]];
                    positions.clear();
                    // The pattern contains every pair of the element's unknowns.
                    positions.extend(
                        runs.iter()
                            .map(|&(_, _, u0)| row.binary_search(&u0).unwrap_or_else(|_| unreachable!())),
                    );
                    positions_of = first;
                }
                let k_row = &mut k[p.row_ptr[ua] - part.k_offset..p.row_ptr[ua + 1] - part.k_offset];
                let ke_row = &ke[a * n..(a + 1) * n];
                for (&(b0, len, _), &pos) in runs.iter().zip(&positions) {
                    for (kv, &x) in k_row[pos..pos + len].iter_mut().zip(&ke_row[b0..b0 + len]) {
                        *kv += x;
                    }
                }
            }
        }
    }
}

impl Model {
    /// The tangent's pattern with its runs of identical rows, built on first use.
    fn scatter_pattern(&self) -> &ScatterPattern {
        self.pattern.get_or_init(|| {
            let cliques: Vec<&[usize]> = self
                .elements
                .iter()
                .map(|me| me.coords.as_slice())
                .chain(self.loads.iter().map(|l| l.coords.as_slice()))
                .collect();
            let pattern = build_pattern(
                &cliques,
                &self.unknown_of,
                &self.coord_of_unknown,
                self.q_ref.len(),
            );
            let run_start = identical_row_runs(&pattern);
            ScatterPattern { pattern, run_start }
        })
    }

    /// Number of nodes.
    pub fn n_nodes(&self) -> usize {
        self.nodes.len()
    }
    /// Number of elements.
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }
    /// Element `e`.
    pub fn element(&self, e: usize) -> &dyn Element {
        self.elements[e].element.as_ref()
    }
    /// The global nodal vectors, in the order of the global coordinates (three each).
    pub fn nodal_vectors(&self) -> &[NodalVector] {
        &self.vectors
    }
    /// Reference position of a node.
    pub fn node_reference_position(&self, node: usize) -> [f64; 3] {
        self.nodes[node]
    }
    /// Number of global coordinates (fixed and free).
    pub fn n_coordinates(&self) -> usize {
        self.q_ref.len()
    }
    /// The global reference coordinates `q₀` (fixed and free).
    pub fn reference_coordinates(&self) -> &[f64] {
        &self.q_ref
    }

    /// Index of the nodal vector `functional` at `node`.
    pub fn vector_index(&self, node: usize, functional: Functional) -> Option<usize> {
        self.vectors
            .binary_search(&NodalVector {
                node,
                functional: (functional.dx, functional.dy, functional.dz),
            })
            .ok()
    }

    /// All global coordinates for the unknowns `u`.
    pub fn coordinates(&self, u: &[f64]) -> Vec<f64> {
        let mut q = self.values.clone();
        for (k, c) in self.coord_of_unknown.iter().enumerate() {
            q[*c] = u[k];
        }
        for (v, fr) in &self.vector_frames {
            let g = fr.to_global(&Vector3::new(q[3 * v], q[3 * v + 1], q[3 * v + 2]));
            q[3 * v..3 * v + 3].copy_from_slice(g.as_slice());
        }
        q
    }

    /// The local frame of nodal vector `v` when its coordinates (and unknowns) are its
    /// components in that frame (supports in a local frame, symmetry planes), else `None`.
    pub fn vector_frame(&self, v: usize) -> Option<&LocalFrame> {
        self.vector_frames
            .binary_search_by_key(&v, |(w, _)| *w)
            .ok()
            .map(|i| &self.vector_frames[i].1)
    }

    /// The part of a vector `g` (global components) at nodal vector `v` along the directions
    /// the supports fix there, in global components: e.g. the reaction of the supports from
    /// the residual of [`Model::global_residual`].
    pub fn fixed_part(&self, v: usize, g: Vector3<f64>) -> Vector3<f64> {
        match self.vector_frame(v) {
            None => Vector3::from_fn(|a, _| if self.is_fixed(3 * v + a) { g[a] } else { 0.0 }),
            Some(fr) => {
                let mut t = fr.to_local(&g);
                for a in 0..3 {
                    if !self.is_fixed(3 * v + a) {
                        t[a] = 0.0;
                    }
                }
                fr.to_global(&t)
            }
        }
    }

    /// The element coordinates of element `e` from global coordinates.
    pub fn element_coordinates(&self, e: usize, q: &[f64]) -> Vec<f64> {
        self.elements[e].coords.iter().map(|c| q[*c]).collect()
    }

    /// Position of a node (its `r` vector) in the configuration `q`.
    pub fn node_position(&self, q: &[f64], node: usize) -> Option<Vector3<f64>> {
        let v = self.vector_index(node, Functional::new(0, 0, 0))?;
        Some(Vector3::new(q[3 * v], q[3 * v + 1], q[3 * v + 2]))
    }

    /// The global coordinate of unknown `i` (`3 · vector + component`, see
    /// [`Model::nodal_vectors`]), or `None` if there is no such unknown.
    pub fn coordinate_of_unknown(&self, i: usize) -> Option<usize> {
        self.coord_of_unknown.get(i).copied()
    }

    /// Whether a global coordinate is fixed or prescribed (for a nodal vector with a local
    /// frame, [`Model::vector_frame`], coordinate `3v + a` is its local component `a`).
    pub fn is_fixed(&self, coord: usize) -> bool {
        self.unknown_of[coord] == usize::MAX
    }

    /// Global internal forces minus external loads at all coordinates; at fixed
    /// coordinates this is the reaction the supports exert (with opposite sign).
    pub fn global_residual(&self, q: &[f64], lambda: f64) -> Result<Vec<f64>, SystemError> {
        let mut r = vec![0.0; q.len()];
        for (e, me) in self.elements.iter().enumerate() {
            let qe = self.element_coordinates(e, q);
            let mut fe = vec![0.0; qe.len()];
            me.element
                .internal_force(&qe, &mut fe)
                .map_err(|err| SystemError {
                    message: format!("element {e}: {err}"),
                })?;
            for (k, c) in me.coords.iter().enumerate() {
                r[*c] += fe[k];
            }
        }
        for ((rc, fe), fd) in r.iter_mut().zip(&self.f_ext).zip(&self.f_dead) {
            *rc -= lambda * fe + fd;
        }
        for (l, fl) in self.loads.iter().zip(self.configuration_forces(q)?) {
            for (c, f) in l.coords.iter().zip(fl) {
                r[*c] -= lambda * f;
            }
        }
        Ok(r)
    }

    /// The internal forces of the linearized model at all coordinates,
    /// `Q_int(q₀) + K(q₀) (q − q₀)`, element by element from the exact element tangents at
    /// `q₀ = coordinates(initial_unknowns())`, the reference with the prescribed values
    /// applied: the state the linear analysis linearizes about (its first Newton iterate).
    fn linearized_internal_force(&self, q: &[f64]) -> Result<Vec<f64>, SystemError> {
        let q_lin = self.coordinates(&self.initial_unknowns());
        let mut r = vec![0.0; q.len()];
        for (e, me) in self.elements.iter().enumerate() {
            let q0 = self.element_coordinates(e, &q_lin);
            let n = q0.len();
            let dq: Vec<f64> = me.coords.iter().map(|c| q[*c] - q_lin[*c]).collect();
            let mut fe = vec![0.0; n];
            let mut ke = vec![0.0; n * n];
            me.element
                .force_and_tangent(&q0, &mut fe, &mut ke)
                .map_err(|err| SystemError {
                    message: format!("element {e}: {err}"),
                })?;
            for (a, c) in me.coords.iter().enumerate() {
                r[*c] += fe[a] + (0..n).map(|b| ke[a * n + b] * dq[b]).sum::<f64>();
            }
        }
        Ok(r)
    }

    /// [`Model::global_residual`] of the linearized model (the linear analysis's
    /// equations): `Q_int(q₀) + K(q₀) (q − q₀) − λ F − F_dead` at all coordinates. At the
    /// free coordinates it vanishes for the linear solution; at fixed coordinates it is the
    /// reaction of the linear analysis (with opposite sign), which balances the loads
    /// exactly as the nonlinear reactions do (a rigid translation is in the null space of
    /// `K(q₀)`), where the nonlinear residual of a linear state would not.
    pub fn linearized_residual(&self, q: &[f64], lambda: f64) -> Result<Vec<f64>, SystemError> {
        let mut r = self.linearized_internal_force(q)?;
        for ((rc, fe), fd) in r.iter_mut().zip(&self.f_ext).zip(&self.f_dead) {
            *rc -= lambda * fe + fd;
        }
        Ok(r)
    }

    /// The strain energy of the linearized model about a stress-free `q₀` (see
    /// [`Model::linearized_residual`]), `½ (q − q₀)ᵀ K(q₀) (q − q₀)`: the energy a linear
    /// analysis reports.
    pub fn linearized_energy(&self, q: &[f64]) -> Result<f64, SystemError> {
        let q_lin = self.coordinates(&self.initial_unknowns());
        let f = self.linearized_internal_force(q)?;
        Ok(0.5
            * f.iter()
                .zip(q.iter().zip(&q_lin))
                .map(|(fc, (a, b))| fc * (a - b))
                .sum::<f64>())
    }

    /// Evaluate elements in parallel batches and scatter them in parallel over row ranges,
    /// bit-identical to a sequential scatter ([`Batch::scatter`]).
    fn assemble(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        k_values: Option<&mut [f64]>,
    ) -> Result<AssemblyTimings, SystemError> {
        let q = self.coordinates(u);
        self.assemble_with(&q, lambda, r, k_values, &|_, me, qe, fe, ke| match ke {
            Some(ke) => me.element.force_and_tangent(qe, fe, ke),
            None => me.element.internal_force(qe, fe),
        })
    }

    /// The energy–momentum residual of the step `u₀ → u₁` (see
    /// [`crate::system::InertialSystem::discrete_gradient`]): every element's discrete
    /// gradient with dissipation `chi`, minus the dead loads at `lambda`; the tangent
    /// `∂r/∂u₁` (non-symmetric) if asked.
    fn assemble_discrete_gradient(
        &self,
        u0: &[f64],
        u1: &[f64],
        chi: f64,
        lambda: f64,
        r: &mut [f64],
        k_values: Option<&mut [f64]>,
    ) -> Result<AssemblyTimings, SystemError> {
        if let Some(l) = self.loads.first() {
            return Err(SystemError {
                message: format!(
                    "the energy–momentum scheme takes dead loads only; {} depends on the configuration",
                    l.load.describe()
                ),
            });
        }
        let q0 = self.coordinates(u0);
        let q1 = self.coordinates(u1);
        self.assemble_with(&q1, lambda, r, k_values, &|e, me, qe, fe, ke| {
            let q0e = self.element_coordinates(e, &q0);
            me.element.discrete_gradient(&q0e, qe, chi, fe, ke)
        })
    }

    /// [`Model::assemble`] with the element evaluation `evaluate(e, element, q_e, f_e, K_e)`
    /// at global coordinates `q`.
    fn assemble_with(
        &self,
        q: &[f64],
        lambda: f64,
        r: &mut [f64],
        mut k_values: Option<&mut [f64]>,
        evaluate: &ElementEvaluation<'_>,
    ) -> Result<AssemblyTimings, SystemError> {
        r.iter_mut().for_each(|x| *x = 0.0);
        if let Some(k) = k_values.as_deref_mut() {
            // Millions of entries on large models: cleared by all threads.
            k.par_chunks_mut(1 << 15).for_each(|c| c.fill(0.0));
        }
        let want_k = k_values.is_some();
        let scatter_pattern = want_k.then(|| self.scatter_pattern());
        let pattern = scatter_pattern.map(|sp| &sp.pattern);
        let mut timings = AssemblyTimings::default();
        let threads = rayon::current_num_threads().max(1) as f64;
        // One buffer for a whole batch, reused: per element its coordinates, forces and
        // (if asked) tangent. No allocation per element evaluation.
        let max_n = self.elements.iter().map(|me| me.coords.len()).max().unwrap_or(0);
        let stride = 2 * max_n + if want_k { max_n * max_n } else { 0 };
        let mut buffer = vec![0.0; BATCH.min(self.elements.len()) * stride];
        let threads_n = rayon::current_num_threads().max(1);
        for start in (0..self.elements.len()).step_by(BATCH) {
            let end = (start + BATCH).min(self.elements.len());
            let t0 = Instant::now();
            let results: Vec<Result<f64, SystemError>> = buffer[..(end - start) * stride]
                .par_chunks_mut(stride)
                .enumerate()
                .map(|(offset, chunk)| {
                    let t = Instant::now();
                    let e = start + offset;
                    let me = &self.elements[e];
                    let n = me.coords.len();
                    let (qe, rest) = chunk.split_at_mut(max_n);
                    let (fe, ke) = rest.split_at_mut(max_n);
                    for (qa, c) in qe.iter_mut().zip(&me.coords) {
                        *qa = q[*c];
                    }
                    let res = evaluate(e, me, &qe[..n], &mut fe[..n], want_k.then(|| &mut ke[..n * n]));
                    if !me.frames.is_empty() {
                        let k = if want_k { Some(&mut ke[..n * n]) } else { None };
                        to_local_components(&me.frames, n, fe, k);
                    }
                    res.map(|_| t.elapsed().as_secs_f64()).map_err(|err| SystemError {
                        message: format!("element {e} ({}): {err}", me.element.name()),
                    })
                })
                .collect();
            let batch_wall = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let mut element_cpu = 0.0;
            for res in results {
                element_cpu += res?;
            }
            let batch = Batch {
                buffer: &buffer,
                stride,
                max_n,
                elements: &self.elements[start..end],
            };
            let band = row_band(batch.elements, &self.unknown_of);
            let rows = row_partition(r.len(), band.clone(), pattern, threads_n);
            let mut parts = split_rows(r, k_values.as_deref_mut().zip(pattern), &rows);
            parts
                .par_iter_mut()
                .filter(|part| part.first >= band.start && part.first + part.r.len() <= band.end)
                .for_each(|part| batch.scatter(part, &self.unknown_of, scatter_pattern));
            timings.element_seconds += batch_wall.min(element_cpu / threads).max(0.0);
            timings.scatter_seconds += t1.elapsed().as_secs_f64();
        }
        for ((rk, f), d) in r.iter_mut().zip(&self.load_unknowns).zip(&self.dead_unknowns) {
            *rk -= lambda * f + d;
        }
        if lambda != 0.0 {
            self.add_configuration_loads(q, lambda, r, k_values)?;
        }
        if let Some((i, _)) = r.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SystemError {
                message: format!("non-finite residual at unknown {i}"),
            });
        }
        Ok(timings)
    }

    /// The forces `f(x)` of every configuration-dependent load at `q` (global coordinates),
    /// at load factor 1, in the order of [`Model::configuration_load_coordinates`].
    pub fn configuration_forces(&self, q: &[f64]) -> Result<Vec<Vec<f64>>, SystemError> {
        self.loads
            .iter()
            .map(|l| {
                let x: Vec<f64> = l.coords.iter().map(|c| q[*c]).collect();
                let mut f = vec![0.0; x.len()];
                l.load.force(&x, &mut f).map_err(|m| SystemError {
                    message: format!("{}: {m}", l.load.describe()),
                })?;
                Ok(f)
            })
            .collect()
    }

    /// The global coordinates of each configuration-dependent load.
    pub fn configuration_load_coordinates(&self) -> Vec<&[usize]> {
        self.loads.iter().map(|l| l.coords.as_slice()).collect()
    }

    /// Whether the model has a load without a potential (its tangent is then non-symmetric).
    pub fn has_nonconservative_loads(&self) -> bool {
        self.loads.iter().any(|l| !l.load.is_conservative())
    }

    /// `r −= λ f(x)` and `K −= λ ∂f/∂x` of the configuration-dependent loads over the free
    /// unknowns.
    fn add_configuration_loads(
        &self,
        q: &[f64],
        lambda: f64,
        r: &mut [f64],
        mut k_values: Option<&mut [f64]>,
    ) -> Result<(), SystemError> {
        for l in &self.loads {
            let n = l.coords.len();
            let x: Vec<f64> = l.coords.iter().map(|c| q[*c]).collect();
            let mut f = vec![0.0; n];
            let mut j = vec![0.0; if k_values.is_some() { n * n } else { 0 }];
            let res = if k_values.is_some() {
                l.load.force_and_jacobian(&x, &mut f, &mut j)
            } else {
                l.load.force(&x, &mut f)
            };
            res.map_err(|m| SystemError {
                message: format!("{}: {m}", l.load.describe()),
            })?;
            for (a, ca) in l.coords.iter().enumerate() {
                let ua = self.unknown_of[*ca];
                if ua == usize::MAX {
                    continue;
                }
                r[ua] -= lambda * f[a];
                if let Some(k) = k_values.as_deref_mut() {
                    for (b, cb) in l.coords.iter().enumerate() {
                        let ub = self.unknown_of[*cb];
                        if ub == usize::MAX {
                            continue;
                        }
                        // The pattern holds every pair of a load's unknowns.
                        let pos = self.pattern().find(ua, ub).unwrap_or_else(|| unreachable!());
                        k[pos] -= lambda * j[a * n + b];
                    }
                }
            }
        }
        Ok(())
    }

    /// The external load vector (global coordinates) at `λ = 1`.
    pub fn external_load(&self) -> &[f64] {
        &self.f_ext
    }

    /// Total elastic energy of the configuration `q` (global coordinates).
    pub fn energy_of(&self, q: &[f64]) -> Result<f64, SystemError> {
        let mut w = 0.0;
        for (e, me) in self.elements.iter().enumerate() {
            let qe = self.element_coordinates(e, q);
            w += me.element.energy(&qe).map_err(|err| SystemError {
                message: format!("element {e}: {err}"),
            })?;
        }
        Ok(w)
    }

    /// Approximate bytes held by the model (element data excluded), for memory reports.
    pub fn heap_bytes(&self) -> usize {
        8 * (self.q_ref.len() * 4 + self.unknown_of.len() + self.coord_of_unknown.len())
            + self.pattern.get().map_or(0, |p| {
                8 * (p.pattern.col_idx.len() + p.pattern.row_ptr.len() + p.run_start.len())
            })
            + self.elements.iter().map(|e| 8 * e.coords.len()).sum::<usize>()
    }
}

impl StaticSystem for Model {
    fn n_unknowns(&self) -> usize {
        self.coord_of_unknown.len()
    }
    fn pattern(&self) -> &SparsityPattern {
        &self.scatter_pattern().pattern
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        if self.vector_frames.is_empty() {
            return self.coord_of_unknown.iter().map(|c| self.q_ref[*c]).collect();
        }
        let mut t = self.q_ref.clone();
        to_local_in_place(&self.vector_frames, &mut t);
        self.coord_of_unknown.iter().map(|c| t[*c]).collect()
    }
    fn residual(&self, u: &[f64], lambda: f64, r: &mut [f64]) -> Result<(), SystemError> {
        self.assemble(u, lambda, r, None).map(|_| ())
    }
    fn residual_and_tangent(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        k_values: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError> {
        self.assemble(u, lambda, r, Some(k_values))
    }
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError> {
        self.energy_of(&self.coordinates(u))
    }
    fn load_norm(&self) -> f64 {
        self.load_norm
    }
    fn tangent_is_symmetric(&self) -> bool {
        !self.has_nonconservative_loads()
    }
    /// Only the configuration-dependent loads (`λ f(x)`: the moments, which act through the
    /// current slopes, dead or follower) put `λ` into the tangent; nodal forces and the
    /// element loads (point, edge, surface, gravity) are dead.
    fn tangent_depends_on_load_factor(&self) -> bool {
        !self.loads.is_empty()
    }
}

impl crate::system::InertialSystem for Model {
    fn discrete_gradient(
        &self,
        u0: &[f64],
        u1: &[f64],
        chi: f64,
        lambda: f64,
        r: &mut [f64],
        k_values: Option<&mut [f64]>,
    ) -> Result<(), SystemError> {
        self.assemble_discrete_gradient(u0, u1, chi, lambda, r, k_values)
            .map(|_| ())
    }

    /// Assembles `M = Σ_e m_e ⊗ I₃` (thesis eq. 6.13) over the free unknowns: element
    /// coordinate `3 I + a` is component `a` of the element's `I`-th nodal vector.
    fn mass_values(&self, density: f64, m_values: &mut [f64]) -> Result<(), SystemError> {
        if !(density.is_finite() && density > 0.0) {
            return Err(SystemError {
                message: format!(
                    "the mass matrix needs a positive, finite mass density (material.density = {density})"
                ),
            });
        }
        m_values.iter_mut().for_each(|x| *x = 0.0);
        MASS_MATRICES_BUILT.fetch_add(self.elements.len(), Ordering::Relaxed);
        for (e, me) in self.elements.iter().enumerate() {
            let m = me.element.scalar_mass_matrix(density);
            let ns = me.coords.len() / 3;
            if !me.frames.is_empty() && m.len() == ns * ns {
                // m ⊗ I₃ carried to the local components, then scattered whole.
                let n = 3 * ns;
                let mut full = vec![0.0; n * n];
                for i in 0..ns {
                    for j in 0..ns {
                        for a in 0..3 {
                            full[(3 * i + a) * n + 3 * j + a] = m[i * ns + j];
                        }
                    }
                }
                to_local_components(&me.frames, n, &mut vec![0.0; n], Some(&mut full));
                for (a, ca) in me.coords.iter().enumerate() {
                    let ua = self.unknown_of[*ca];
                    for (b, cb) in me.coords.iter().enumerate() {
                        let ub = self.unknown_of[*cb];
                        if ua != usize::MAX && ub != usize::MAX && full[a * n + b] != 0.0 {
                            let pos = self.pattern().find(ua, ub).unwrap_or_else(|| unreachable!());
                            m_values[pos] += full[a * n + b];
                        }
                    }
                }
                continue;
            }
            if m.len() != ns * ns || m.iter().any(|x| !x.is_finite()) {
                return Err(SystemError {
                    message: format!(
                        "element {e} ({}): invalid scalar mass matrix ({} entries for {ns} shape functions)",
                        me.element.name(),
                        m.len()
                    ),
                });
            }
            for i in 0..ns {
                for a in 0..3 {
                    let ui = self.unknown_of[me.coords[3 * i + a]];
                    if ui == usize::MAX {
                        continue;
                    }
                    for j in 0..ns {
                        let uj = self.unknown_of[me.coords[3 * j + a]];
                        if uj == usize::MAX {
                            continue;
                        }
                        // The pattern holds every pair of an element's unknowns.
                        let pos = self.pattern().find(ui, uj).unwrap_or_else(|| unreachable!());
                        m_values[pos] += m[i * ns + j];
                    }
                }
            }
        }
        Ok(())
    }
}

impl Model {
    /// Linear momentum `P = ∫ ρ ṙ dV` and angular momentum about the origin
    /// `L = ∫ ρ r × ṙ dV` for global coordinates `q` and velocities `q̇`: with `r = Σ_I N_I q_I`,
    /// `L = Σ_e Σ_IJ m_IJ q_I × q̇_J` and `P = Σ_e Σ_{I ∈ r} Σ_J m_IJ q̇_J` (a translation
    /// moves the position vectors `r` only, so `Σ_{I ∈ r} N_I = 1`); `m` is the scalar mass
    /// matrix of thesis eq. 6.13.
    pub fn momentum(&self, density: f64, q: &[f64], q_dot: &[f64]) -> ([f64; 3], [f64; 3]) {
        let mut p = [0.0; 3];
        let mut l = [0.0; 3];
        MASS_MATRICES_BUILT.fetch_add(self.elements.len(), Ordering::Relaxed);
        for (e, me) in self.elements.iter().enumerate() {
            let m = me.element.scalar_mass_matrix(density);
            let dofs = me.element.dofs();
            let ns = dofs.len();
            let qe = self.element_coordinates(e, q);
            let ve = self.element_coordinates(e, q_dot);
            for i in 0..ns {
                let is_position = dofs[i].functional == Functional::new(0, 0, 0);
                for j in 0..ns {
                    let mij = m[i * ns + j];
                    let (a, b) = (&qe[3 * i..3 * i + 3], &ve[3 * j..3 * j + 3]);
                    if is_position {
                        for c in 0..3 {
                            p[c] += mij * b[c];
                        }
                    }
                    l[0] += mij * (a[1] * b[2] - a[2] * b[1]);
                    l[1] += mij * (a[2] * b[0] - a[0] * b[2]);
                    l[2] += mij * (a[0] * b[1] - a[1] * b[0]);
                }
            }
        }
        (p, l)
    }
}
