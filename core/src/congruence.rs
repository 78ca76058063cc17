//! Congruent elements: one built element shared by every element of a mesh whose
//! reference geometry is the same up to a translation.
//!
//! Every energy of this crate is objective and depends on the reference configuration only
//! through derivatives of the reference map (metrics, curvatures, measures; no density
//! takes the position `r` itself, [`crate::density::KinematicVector`]), so an element's
//! integration-point data — shape rows, reference metrics, the exact expansions of
//! quadratic densities, lane batches — are those of any translate of it. On a structured
//! mesh all elements are translates: [`CongruenceClasses`] builds one element per class of
//! translates and gives every member a [`CongruentElement`], which holds only its own
//! reference coordinates `q₀` and delegates the rest to the shared one (energy, forces,
//! tangents, the oracle, mass matrices and element loads, all translation invariant).
//! Element loads of a class are computed once per distinct load and cached.
//!
//! Two elements are translates when their corners relative to the first corner agree
//! after rounding to a quantum of `2⁻⁴⁰ ≈ 9·10⁻¹³` times the first element's diameter: a
//! generated mesh's spacing varies in the last bits (`x_{i+1} − x_i` is not the same
//! floating-point number for every `i`), far below this quantum, while any genuine
//! difference of geometry is far above it. A member then differs from the element it
//! would have built by a perturbation of its reference geometry below `10⁻¹²` relative,
//! the order of the rounding that its own absolute coordinates already carry.

use crate::element::{Directional, Edge, Element, ElementError, ElementLoad};
use crate::interpolation::{Functional, NodalDof};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// The quantum of the congruence key, relative to the first element's diameter.
const RELATIVE_QUANTUM: f64 = 1.0 / (1u64 << 40) as f64;

/// One element shared by a class of translates, with its element loads computed once.
struct Shared {
    element: Box<dyn Element>,
    /// The first corner of the element that was built.
    origin: Vector3<f64>,
    /// `Q_f` of each distinct load asked for so far (the model builder asks per element).
    loads: Mutex<Vec<(ElementLoad, Arc<[f64]>)>>,
}

/// An element of a class of translates: its own reference coordinates, everything else
/// from the element shared by the class (see the module documentation).
pub struct CongruentElement {
    shared: Arc<Shared>,
    q0: Box<[f64]>,
}

impl CongruentElement {
    /// Whether `self` and `other` share their element.
    pub fn shares_with(&self, other: &CongruentElement) -> bool {
        Arc::ptr_eq(&self.shared, &other.shared)
    }
}

impl Element for CongruentElement {
    fn name(&self) -> &str {
        self.shared.element.name()
    }
    fn dofs(&self) -> &'static [NodalDof] {
        self.shared.element.dofs()
    }
    fn n_nodes(&self) -> usize {
        self.shared.element.n_nodes()
    }
    fn n_dof(&self) -> usize {
        self.shared.element.n_dof()
    }
    fn reference_coordinates(&self) -> &[f64] {
        &self.q0
    }
    fn half_extents(&self) -> [f64; 3] {
        self.shared.element.half_extents()
    }
    fn energy(&self, q: &[f64]) -> Result<f64, ElementError> {
        self.shared.element.energy(q)
    }
    fn internal_force(&self, q: &[f64], f: &mut [f64]) -> Result<f64, ElementError> {
        self.shared.element.internal_force(q, f)
    }
    fn force_and_tangent(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> Result<f64, ElementError> {
        self.shared.element.force_and_tangent(q, f, k)
    }
    fn discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        k: Option<&mut [f64]>,
    ) -> Result<f64, ElementError> {
        self.shared.element.discrete_gradient(q0, q1, chi, f, k)
    }
    fn shape_values(&self, xi: [f64; 3]) -> Vec<f64> {
        self.shared.element.shape_values(xi)
    }
    fn scalar_mass_matrix(&self, density: f64) -> Vec<f64> {
        self.shared.element.scalar_mass_matrix(density)
    }
    fn generalized_force(&self, load: &ElementLoad) -> Vec<f64> {
        let mut cache = self.shared.loads.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, f)) = cache.iter().find(|(l, _)| l == load) {
            return f.to_vec();
        }
        let f = self.shared.element.generalized_force(load);
        cache.push((*load, Arc::from(f.as_slice())));
        f
    }
    fn oracle_directional(&self, q: &[f64], v: &[f64], w: &[f64]) -> Option<Directional> {
        self.shared.element.oracle_directional(q, v, w)
    }
    // Edge rules and shape gradients depend on the reference map's derivatives only, the
    // same for every translate.
    fn edge_rule(&self, edge: Edge) -> Vec<([f64; 3], f64)> {
        self.shared.element.edge_rule(edge)
    }
    fn shape_gradients(&self, xi: [f64; 3]) -> Option<[Vec<f64>; 3]> {
        self.shared.element.shape_gradients(xi)
    }
    /// The shared element's recovery (strains and stresses depend on derivatives of the
    /// reference map only), with the reference positions of the material points moved by
    /// this member's translation.
    fn recover(
        &self,
        q: &[f64],
        request: &crate::stress::RecoveryRequest,
    ) -> Option<Result<crate::stress::ElementRecovery, ElementError>> {
        let shared_q0 = self.shared.element.reference_coordinates();
        let shift: [f64; 3] = std::array::from_fn(|a| self.q0[a] - shared_q0[a]);
        self.shared.element.recover(q, request).map(|r| {
            r.map(|mut rec| {
                for p in &mut rec.points {
                    for (x, d) in p.reference_position.iter_mut().zip(shift) {
                        *x += d;
                    }
                }
                rec
            })
        })
    }
}

/// Classes of translates met while building a mesh (see the module documentation): the
/// first element of a class is built, later members share it.
#[derive(Default)]
pub struct CongruenceClasses {
    /// The quantum of the key (set by the first element).
    quantum: Option<f64>,
    /// Key → the shared element of the class.
    classes: HashMap<Box<[i64]>, Arc<Shared>>,
    /// The key of the element being looked up (reused).
    key: Vec<i64>,
}

impl CongruenceClasses {
    /// No classes yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of classes (distinct elements built).
    pub fn len(&self) -> usize {
        self.classes.len()
    }

    /// Whether no element was added.
    pub fn is_empty(&self) -> bool {
        self.classes.is_empty()
    }

    /// The element whose reference geometry is given by `corners` (the corners of its
    /// reference map; every other parameter of the element — material, thickness, options
    /// — must be the same for all elements of these classes): the shared element of its
    /// class with `q₀` translated to `corners[0]`, or, for a new class, the element
    /// `build()` returns, kept for later members. `build` runs only for a new class.
    pub fn element<E>(
        &mut self,
        corners: &[Vector3<f64>],
        build: impl FnOnce() -> Result<Box<dyn Element>, E>,
    ) -> Result<Box<dyn Element>, E> {
        let origin = corners.first().copied().unwrap_or_else(Vector3::zeros);
        let quantum = *self.quantum.get_or_insert_with(|| {
            let diameter = corners.iter().map(|c| (c - origin).norm()).fold(0.0f64, f64::max);
            RELATIVE_QUANTUM * diameter.max(f64::MIN_POSITIVE)
        });
        self.key.clear();
        for c in corners.iter().skip(1) {
            for x in (c - origin).iter() {
                self.key.push((x / quantum).round() as i64);
            }
        }
        if let Some(shared) = self.classes.get(self.key.as_slice()) {
            let shift = origin - shared.origin;
            let element = &shared.element;
            let mut q0: Box<[f64]> = element.reference_coordinates().into();
            for (k, d) in element.dofs().iter().enumerate() {
                if d.functional == Functional::new(0, 0, 0) {
                    for a in 0..3 {
                        q0[3 * k + a] += shift[a];
                    }
                }
            }
            return Ok(Box::new(CongruentElement {
                shared: Arc::clone(shared),
                q0,
            }));
        }
        let element = build()?;
        let q0: Box<[f64]> = element.reference_coordinates().into();
        let shared = Arc::new(Shared {
            element,
            origin,
            loads: Mutex::new(Vec::new()),
        });
        self.classes
            .insert(self.key.as_slice().into(), Arc::clone(&shared));
        Ok(Box::new(CongruentElement { shared, q0 }))
    }
}
