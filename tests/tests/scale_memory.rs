//! Scale: memory per element of a structured mesh (congruent elements share one built
//! element, `ancf_core::congruence`), the sharing's agreement with elements built one by
//! one, and the size estimate against the measured model and factor sizes.
//!
//! Bytes are counted with the counting allocator (deterministic), never from the resident
//! set size.

use ancf::alloc::{measure_heap, CountingAllocator};
use ancf::scene::{BuiltScene, SceneFile};
use ancf_core::system::StaticSystem;
use ancf_elements::registry::Registry;
use ancf_solvers::{LinearSolverOptions, SparseSymmetricSolver};
use std::path::Path;

#[global_allocator]
static ALLOCATOR: CountingAllocator = CountingAllocator;

/// The bundled B1 scene (`scenes/ss-plate.toml`, thin48-c1) on an `n × n` mesh of the
/// plate `lx × lx`.
fn ss_plate(n: usize, lx: f64) -> SceneFile {
    let base = include_str!("../../scenes/ss-plate.toml");
    let text = base
        .replace("nx = 16", &format!("nx = {n}"))
        .replace("ny = 16", &format!("ny = {n}"))
        .replace("lx = 1.0", &format!("lx = {lx:?}"))
        .replace("ly = 1.0", &format!("ly = {lx:?}"));
    assert!(
        text.contains(&format!("nx = {n}")),
        "the template's mesh line changed"
    );
    SceneFile::parse(Path::new("ss-plate.toml"), text).expect("the scene parses")
}

/// Heap bytes the built scene keeps (elements, model, mesh), counted on this thread.
fn built_bytes(file: &SceneFile, share: bool) -> (BuiltScene, usize) {
    let registry = Registry::standard();
    let (built, bytes) = measure_heap(|| file.build_sharing(&registry, None, share));
    let built = built.expect("the scene builds");
    (built, bytes.expect("the counting allocator is installed"))
}

/// Done-when 3 of issue 16: at most 3 KB of model memory per element on a structured
/// mesh. Counted: all the built scene keeps (elements, dof maps, reference coordinates,
/// loads, mesh); the tangent's pattern is built on first use and not part of it. Built one
/// by one, each thin48-c1 element keeps its own integration-point tables (about 19 KB),
/// which is what the sharing removes.
#[test]
fn a_structured_mesh_keeps_at_most_3_kb_per_element() {
    let file = ss_plate(48, 1.0);
    let (built, shared) = built_bytes(&file, true);
    let n = built.model.n_elements();
    assert_eq!(n, 48 * 48);
    let per_element = shared as f64 / n as f64;
    assert!(per_element <= 3072.0, "{per_element:.0} bytes per element");
    // The model's own count (element data excluded; used by the Gmsh size estimate): at
    // least its coordinate tables (q₀, values and loads, four per coordinate, and the
    // unknown maps), at most what the allocator counted for the whole scene.
    let model_bytes = built.model.heap_bytes();
    let tables = 8 * 5 * built.model.n_coordinates();
    assert!(
        (tables..=shared).contains(&model_bytes),
        "Model::heap_bytes = {model_bytes}: outside [{tables}, {shared}]"
    );
    let (_, unshared) = built_bytes(&ss_plate(8, 1.0), false);
    let unshared_per_element = unshared as f64 / 64.0;
    eprintln!("bytes per element: shared {per_element:.0}, built one by one {unshared_per_element:.0}");
    assert!(
        unshared_per_element > 4.0 * per_element,
        "elements built one by one keep {unshared_per_element:.0} bytes each, shared {per_element:.0}"
    );
}

/// A state away from the reference: a smooth deflection and in-plane stretch of every
/// free unknown, so that membrane and bending terms and the geometric stiffness all act.
fn deformed(model: &ancf_core::model::Model) -> Vec<f64> {
    let mut u = model.initial_unknowns();
    for (i, x) in u.iter_mut().enumerate() {
        let t = i as f64;
        *x += 1e-3 * (0.37 * t).sin() + 5e-4 * (0.11 * t).cos();
    }
    u
}

/// Residual and tangent of the model at `u`.
fn evaluate(model: &ancf_core::model::Model, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let n = model.n_unknowns();
    let mut r = vec![0.0; n];
    let mut k = vec![0.0; model.pattern().nnz()];
    model
        .residual_and_tangent(u, 1.0, &mut r, &mut k)
        .expect("the model evaluates");
    (r, k)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The shared elements against elements built one by one, on a mesh whose spacing is not
/// a binary fraction (`1/12`: the corners' differences vary in their last bits from
/// element to element, and so do the reference tables each element computes from its
/// absolute coordinates). The two models are the same energy up to that rounding: their
/// reference coordinates agree to a few ulps, their tangents and residuals to `1e-12` of
/// their largest entry (a reference-geometry perturbation of `δ ≈ 1e-15` relative enters
/// the membrane strain `(g·g − g₀·g₀)/2` amplified by `|g|²/|ε|` ≲ 1e3 at this state;
/// measured 6e-14 for the residual and 6e-15 for the tangent).
#[test]
fn shared_elements_agree_with_elements_built_one_by_one() {
    let file = ss_plate(12, 1.0);
    let (shared, _) = built_bytes(&file, true);
    let (single, _) = built_bytes(&file, false);
    let (ms, m1) = (&shared.model, &single.model);
    assert_eq!(ms.n_unknowns(), m1.n_unknowns());
    let (q_s, q_1) = (ms.reference_coordinates(), m1.reference_coordinates());
    for (a, b) in q_s.iter().zip(q_1) {
        assert!(
            (a - b).abs() <= 4.0 * f64::EPSILON * b.abs().max(1.0),
            "{a} vs {b}"
        );
    }
    let u = deformed(m1);
    let (r_s, k_s) = evaluate(ms, &u);
    let (r_1, k_1) = evaluate(m1, &u);
    let (rs, ks) = (max_abs(&r_1), max_abs(&k_1));
    let dr = r_s
        .iter()
        .zip(&r_1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let dk = k_s
        .iter()
        .zip(&k_1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("shared vs one by one: residual {dr:.3e} of {rs:.3e}, tangent {dk:.3e} of {ks:.3e}");
    assert!(dr <= 1e-12 * rs, "residual differs by {dr:.3e} of {rs:.3e}");
    assert!(dk <= 1e-12 * ks, "tangent differs by {dk:.3e} of {ks:.3e}");
    // Not trivially equal: the states are loaded and the comparison would see a change of
    // the geometry (a plate 1e-9 longer).
    let (longer, _) = built_bytes(&ss_plate(12, 1.0 + 1e-9), true);
    let (r_l, _) = evaluate(&longer.model, &u);
    let dl = r_l
        .iter()
        .zip(&r_1)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        dl > 1e3 * dr.max(1e-300),
        "a 1e-9 longer plate changes the residual by only {dl:.3e}"
    );
}

/// The size estimate against what is built: the element bytes it predicts for a shared
/// structured mesh against those counted, and its factor entries against faer's symbolic
/// analysis of the same tangent (the exact storage of `L` after the ordering), within a
/// factor of two (the estimate is a fill formula calibrated on these meshes, not an
/// analysis of the pattern).
#[test]
fn the_size_estimate_matches_the_built_model_and_the_symbolic_factor() {
    let registry = Registry::standard();
    // Calibration on larger meshes: `ANCF_FACTOR_SIZES=128,256 cargo test ... -- --nocapture`
    // prints the measured sizes without checking them.
    let calibration = std::env::var("ANCF_FACTOR_SIZES").ok();
    let sizes: Vec<usize> = match &calibration {
        Some(list) => list.split(',').filter_map(|t| t.trim().parse().ok()).collect(),
        None => vec![16, 32, 64],
    };
    for n in sizes {
        let file = ss_plate(n, 1.0);
        let estimate = file.estimate(&registry).expect("the estimate");
        let (built, bytes) = built_bytes(&file, true);
        let model = &built.model;
        let counted = bytes as f64;
        let predicted = estimate.model_bytes as f64;
        let solver = SparseSymmetricSolver::new(model.pattern(), LinearSolverOptions::default())
            .expect("the symbolic analysis");
        let entries = solver.factor_entries().expect("an LDLᵀ analysis") as f64;
        let estimated = estimate.factor_bytes as f64 / 8.0;
        eprintln!(
            "{n}×{n}: model bytes estimated {predicted:.4e}, counted {counted:.4e}; factor entries \
             estimated {estimated:.4e}, symbolic {entries:.4e} ({} nodes, {} unknowns)",
            model.n_nodes(),
            model.n_unknowns()
        );
        if calibration.is_some() {
            continue;
        }
        assert!(
            predicted >= 0.8 * counted && predicted <= 2.0 * counted,
            "{n}×{n}: model bytes estimated {predicted:.3e}, counted {counted:.3e}"
        );
        assert!(
            estimated >= entries / 2.0 && estimated <= 2.0 * entries,
            "{n}×{n}: factor entries estimated {estimated:.3e}, symbolic analysis {entries:.3e}"
        );
    }
}
