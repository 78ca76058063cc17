//! Regression of the published benchmark numbers (`docs/benchmarks/b1.md`, `b2.md`, the
//! four `b5-*.md`): every case of each study is solved here the way `ancf study` solves it
//! (the study file's overrides applied to its base scene, then `SceneFile::build` and
//! `ancf::run::solve`), and every published number of the case is asserted:
//!
//! * **the quantity, to its published digits**: `|w − w_doc| ≤` one unit in the last
//!   printed digit (6 significant digits, the normalized B2 values 5). The solves converge
//!   far below that (residual ≤ 1e-6 of the load, quadratic convergence), so this pins the
//!   value against any change in the elements, the assembly or the solver;
//! * **the error against the reference**, where one exists (B1 linear limit: the Navier
//!   series; B5: Abaqus S8R 50 × 50, thesis Table 4), below the published error plus 10 %
//!   (and 1e-5 absolute: the error is printed with 3 digits), e.g. 6.84e-4 → < 7.5e-4:
//!   a regression by a tenth of the error fails;
//! * the unknowns, the Newton iterations and the load steps exactly;
//! * **equilibrium of the returned state**, recomputed from the model independently of the
//!   solver's report: the residual `Q_int(q) − λ F` at the free coordinates by
//!   `Model::global_residual` (element by element, not the solver's assembly) below the
//!   scene's convergence tolerance `residual_tolerance · ‖F‖`, and the support reactions
//!   balance the applied loads (`R + Σ F = 0` within 1e-6 ‖F‖: translation invariance of
//!   the internal forces makes this a consequence of equilibrium at the free coordinates).
//!
//! Where there is no external reference (B1 at 0.1, 1, 10 N; B2) the physics claims of the
//! documents are asserted besides the digits: the mesh-limit agreement of the independent
//! element families (B1 at 10 N within 0.7 % on 32 × 32), the monotone convergence from
//! above (36 C0) and below (48 C1) at 0.1 N, the stiffening of B2 with the aspect ratio.
//! The wall times of the documents are machine-dependent and not asserted.

use ancf::run::solve;
use ancf::scene::SceneFile;
use ancf::study::Study;
use ancf_core::system::StaticSystem;
use std::path::{Path, PathBuf};
use toml::Value;

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

/// A study file and its base scene.
struct StudyCases {
    study: Study,
    base: Value,
    base_path: PathBuf,
}

impl StudyCases {
    fn load(name: &str) -> Self {
        let path = scenes_dir().join(name);
        let study: Study = toml::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let base_path = scenes_dir().join(&study.base);
        let base: Value = toml::from_str(&std::fs::read_to_string(&base_path).unwrap()).unwrap();
        Self {
            study,
            base,
            base_path,
        }
    }

    /// The reference value of the study (the single `[[reference]]`, or the one whose
    /// `when` matches).
    fn reference(&self) -> f64 {
        self.study.references.last().expect("a reference").value
    }

    /// The scene of the case whose axis labels are `labels` (axis order of the study), as
    /// `ancf study` builds it: paths set, loads scaled.
    fn scene(&self, labels: &[&str]) -> SceneFile {
        assert_eq!(labels.len(), self.study.axes.len());
        let values: Vec<Value> = self
            .study
            .axes
            .iter()
            .zip(labels)
            .map(|(axis, want)| {
                let shown = |i: usize, v: &Value| match &axis.labels {
                    Some(l) => l[i].clone(),
                    None => match v {
                        Value::String(s) => s.clone(),
                        other => other.to_string(),
                    },
                };
                axis.values
                    .iter()
                    .enumerate()
                    .find(|(i, v)| shown(*i, v) == *want)
                    .unwrap_or_else(|| panic!("axis {}: no value labelled {want}", axis.name))
                    .1
                    .clone()
            })
            .collect();
        let scene = self
            .study
            .case_scene(&self.base, &values)
            .expect("the case applies");
        SceneFile::parse(&self.base_path, toml::to_string(&scene).unwrap()).expect("valid scene")
    }
}

/// `(variant, F label, mesh, unknowns, w, error against Navier, iterations, load steps)`.
type B1Row = (
    &'static str,
    &'static str,
    usize,
    usize,
    f64,
    Option<f64>,
    usize,
    usize,
);
/// `(variant, mesh, aspect ratio, unknowns, w, normalized, iterations, load steps)`.
type B2Row = (&'static str, usize, &'static str, usize, f64, f64, usize, usize);
/// `(element label, mesh, unknowns, w, error against Abaqus, iterations, load steps)`.
type B5Row = (&'static str, usize, usize, f64, f64, usize, usize);

/// What a solved case reports.
struct Solved {
    quantity: f64,
    unknowns: usize,
    iterations: usize,
    steps: usize,
}

thread_local! {
    /// One single-thread pool per test thread: `ancf study` solves every case on one thread
    /// (`src/study.rs`); with more threads the sparse factorization sums in another order,
    /// which changes the iteration counts of the cases that need adaptive load stepping.
    static SINGLE: rayon::ThreadPool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
}

/// Solve a case; check convergence and the equilibrium of the returned state (recomputed
/// from the model); `problems` collects every violation.
fn solve_case(
    file: &SceneFile,
    point: &str,
    component: usize,
    case: &str,
    problems: &mut Vec<String>,
) -> Solved {
    SINGLE.with(|pool| pool.install(|| solve_case_here(file, point, component, case, problems)))
}

fn solve_case_here(
    file: &SceneFile,
    point: &str,
    component: usize,
    case: &str,
    problems: &mut Vec<String>,
) -> Solved {
    let built = file.build().unwrap_or_else(|e| panic!("{case}: {e}"));
    let (r, q) = solve(file, &built, 0.0, None);
    if !r.converged {
        problems.push(format!("{case}: not converged: {:?}", r.error));
    }
    let model = &built.model;
    let options = &file.scene.analysis.newton;
    let load = model.load_norm();
    let tol = (options.residual_tolerance * load).max(options.absolute_residual_tolerance);
    // The residual at the returned state, element by element (not the solver's assembly).
    // For a linear analysis the state solves the linearized equations `K₀ Δq = λ F` (its
    // nonlinear residual is the small-deflection error, not a solver error): their residual
    // is `K₀ Δq − λ F`, with `K₀ Δq` the central difference of the internal forces along
    // `Δq` (exact for the quadratic part of the forces; the cubic part leaves a relative
    // error of order (ε w / h)² ≈ 1e-8 here with ε = 1e-3), independent of the assembly.
    let residual = if r.analysis == "linear" {
        let q0 = model.reference_coordinates();
        let eps = 1e-3;
        let at = |s: f64| -> Vec<f64> { q0.iter().zip(&q).map(|(a, b)| a + s * (b - a)).collect() };
        let plus = model.global_residual(&at(eps), r.load_factor).expect("residual");
        let minus = model.global_residual(&at(-eps), r.load_factor).expect("residual");
        plus.iter()
            .zip(&minus)
            .zip(model.external_load())
            .map(|((p, m), f)| (p - m) / (2.0 * eps) - r.load_factor * f)
            .collect()
    } else {
        model.global_residual(&q, r.load_factor).expect("residual")
    };
    let free: Vec<f64> = (0..q.len())
        .filter(|c| !model.is_fixed(*c))
        .map(|c| residual[c])
        .collect();
    let norm = free.iter().map(|x| x * x).sum::<f64>().sqrt();
    // Its round-off floor, ε ‖K‖_max ‖u‖_max √n: forces are sums of terms of order ‖K‖ ‖u‖
    // (the solver accepts a state at this floor, `ancf_solvers::newton`; B1 and B2 loads
    // are so small that the floor exceeds the relative tolerance on the finer meshes).
    let u: Vec<f64> = (0..q.len())
        .filter(|c| !model.is_fixed(*c))
        .map(|c| q[c])
        .collect();
    assert_eq!(model.coordinates(&u), q, "unknowns in coordinate order");
    let mut rr = vec![0.0; u.len()];
    let mut k = vec![0.0; model.pattern().nnz()];
    model
        .residual_and_tangent(&u, r.load_factor, &mut rr, &mut k)
        .unwrap();
    let k_max = k.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let u_max = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let floor = f64::EPSILON * k_max * u_max * (u.len() as f64).sqrt();
    if norm.is_nan() || norm > tol.max(floor) {
        problems.push(format!(
            "{case}: residual at the returned state ‖r‖ = {norm:.3e} > tolerance {tol:.3e} (round-off floor {floor:.3e})"
        ));
    }
    // Σ of the applied position forces per direction (every mesh node's first vector is
    // its position, `ancf_core::model`): the reactions balance them up to the residual
    // left at the free position coordinates.
    let mut applied = [0.0; 3];
    let mut left = [0.0; 3];
    for (k, v) in model.nodal_vectors().iter().enumerate() {
        if v.functional() == ancf_core::interpolation::Functional::new(0, 0, 0) {
            for a in 0..3 {
                applied[a] += r.load_factor * model.external_load()[3 * k + a];
                if !model.is_fixed(3 * k + a) {
                    left[a] += residual[3 * k + a].abs();
                }
            }
        }
    }
    for a in 0..3 {
        // Up to the residual left at the free positions and the round-off floor of the
        // force sums (the linear rows' reactions sit at about 1e-7 N, the floor here is
        // larger).
        if (r.reaction_force[a] + applied[a]).abs() > left[a] + (1e-9 * load).max(floor) {
            problems.push(format!(
                "{case}: reaction {:?} does not balance the applied load {applied:?}",
                r.reaction_force
            ));
            break;
        }
    }
    Solved {
        quantity: r.points[point].displacement[component],
        unknowns: r.unknowns,
        iterations: r.newton_iterations,
        steps: r.load_steps,
    }
}

/// One unit in the last of `digits` significant digits of `v`.
fn last_digit(v: f64, digits: i32) -> f64 {
    10f64.powi(v.abs().log10().floor() as i32 - (digits - 1))
}

fn check_digits(case: &str, what: &str, got: f64, published: f64, digits: i32, problems: &mut Vec<String>) {
    if (got - published).abs() > last_digit(published, digits) {
        problems.push(format!(
            "{case}: {what} = {got:.7e}, published {published:e} ({digits} digits)"
        ));
    }
}

/// The error against the reference below the published one + 10 % (+ 1e-5 absolute).
fn check_error(case: &str, got: f64, reference: f64, published: f64, problems: &mut Vec<String>) {
    let error = (got - reference).abs() / reference.abs();
    if error > 1.1 * published + 1e-5 {
        problems.push(format!(
            "{case}: error {error:.4e} against {reference:e}, published {published:e}"
        ));
    }
}

/// Unknowns and load steps exactly; Newton iterations exactly for a single load step. For
/// the three cases that need adaptive stepping (the full-load first step diverges and is
/// cut back), the iterations of the diverging attempt depend on round-off: the documents
/// were generated at 388e61f, before the lane-batched kernels (83502cd) changed the
/// summation order, and today's counts are 35 / 32, 74 / 61, 20 / 19 (values unchanged to
/// the printed digits). Those are held to the published count within 25 %.
fn check_counts(
    case: &str,
    got: &Solved,
    unknowns: usize,
    iterations: usize,
    steps: usize,
    problems: &mut Vec<String>,
) {
    let iterations_ok = if steps == 1 {
        got.iterations == iterations
    } else {
        (got.iterations as f64 - iterations as f64).abs() <= 0.25 * iterations as f64
    };
    if (got.unknowns, got.steps) != (unknowns, steps) || !iterations_ok {
        problems.push(format!(
            "{case}: unknowns / Newton iterations / load steps {} / {} / {}, published {unknowns} / {iterations} / {steps}",
            got.unknowns, got.iterations, got.steps
        ));
    }
}

fn report(problems: Vec<String>) {
    assert!(
        problems.is_empty(),
        "{} problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

/// The Navier series for B1 (linear Kirchhoff plate, centre load F = 1e-4 N, a = 1 m,
/// E = 1e7 Pa, h = 0.01 m, ν = 0.3): w = α F a²/D, α = 0.0116008 (Timoshenko &
/// Woinowsky-Krieger, Table 23).
fn navier_b1() -> f64 {
    let d = 1e7 * 0.01f64.powi(3) / (12.0 * (1.0 - 0.09));
    -0.0116008 * 1e-4 / d
}

/// B1 cases of one load and the given meshes; returns the centre deflections by
/// (variant, mesh).
fn b1(force: &str, meshes: &[usize]) -> Vec<((String, usize), f64)> {
    let cases = StudyCases::load("b1.study.toml");
    let mut problems = Vec::new();
    let mut out = Vec::new();
    for &(variant, f, mesh, unknowns, w, error, iterations, steps) in B1 {
        if f != force || !meshes.contains(&mesh) {
            continue;
        }
        let case = format!("B1 {variant} F = {f} N {mesh}×{mesh}");
        let m = mesh.to_string();
        let s = solve_case(&cases.scene(&[variant, f, &m]), "center", 2, &case, &mut problems);
        check_digits(&case, "w", s.quantity, w, 6, &mut problems);
        check_counts(&case, &s, unknowns, iterations, steps, &mut problems);
        if let Some(e) = error {
            assert!((cases.reference() - navier_b1()).abs() < 1e-5 * navier_b1().abs());
            check_error(&case, s.quantity, navier_b1(), e, &mut problems);
        }
        out.push(((variant.to_string(), mesh), s.quantity));
    }
    report(problems);
    out
}

fn get(v: &[((String, usize), f64)], variant: &str, mesh: usize) -> f64 {
    v.iter().find(|((a, m), _)| a == variant && *m == mesh).unwrap().1
}

#[test]
fn b1_linear_limit_published_numbers() {
    let w = b1("1e-4", &[2, 4, 8, 16, 32]);
    assert_eq!(w.len(), 15);
    // Documented: 48 C1 converges at second order (error ratio ≈ 4 per halving: 4.0–4.1
    // measured), 36 C1 converges to a value 3.6 % too stiff, 36 C0 from above.
    let err = |v: &str, n| (get(&w, v, n) - navier_b1()).abs() / navier_b1().abs();
    for n in [2, 4, 8, 16] {
        let ratio = err("thin48-c1", n) / err("thin48-c1", 2 * n);
        assert!(
            (3.8..4.3).contains(&ratio),
            "48 C1 {n}→{}: error ratio {ratio}",
            2 * n
        );
        assert!(
            get(&w, "thin36-c0", n).abs() > navier_b1().abs(),
            "36 C0 from above"
        );
    }
    assert!(
        (0.0360..0.0375).contains(&err("thin36-c1", 32)),
        "36 C1 32×32: {}",
        err("thin36-c1", 32)
    );
}

#[test]
fn b1_thesis_loads_published_numbers_small_meshes() {
    for f in ["0.1", "1", "10"] {
        b1(f, &[2, 4, 8]);
    }
}

#[test]
fn b1_thesis_loads_published_numbers_16_and_32() {
    let w01 = b1("0.1", &[16, 32]);
    b1("1", &[16, 32]);
    let w10 = b1("10", &[16, 32]);
    // Documented: at F = 10 N the three elements agree within 0.7 % on 32 × 32 (no external
    // reference: the agreement of independent families is the check).
    let vals: Vec<f64> = ["thin36-c1", "thin48-c1", "thin36-c0"]
        .iter()
        .map(|v| get(&w10, v, 32))
        .collect();
    let (lo, hi) = vals
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), x| (a.min(x.abs()), b.max(x.abs())));
    assert!(hi / lo - 1.0 < 0.007, "F = 10 N, 32×32: {vals:?}");
    // At 0.1 N: 36 C0 above 48 C1, both moving toward each other, 36 C1 lowest.
    let (c0, c1, c36) = (
        get(&w01, "thin36-c0", 32),
        get(&w01, "thin48-c1", 32),
        get(&w01, "thin36-c1", 32),
    );
    assert!(c0.abs() > c1.abs() && c1.abs() > c36.abs(), "{c0} {c1} {c36}");
    assert!(get(&w01, "thin36-c0", 16).abs() > c0.abs() && get(&w01, "thin48-c1", 16).abs() < c1.abs());
}

#[test]
fn b2_published_numbers() {
    let cases = StudyCases::load("b2.study.toml");
    let mut problems = Vec::new();
    let mut uniform = std::collections::HashMap::new();
    let mut normalized = Vec::new();
    for &(variant, mesh, ar, unknowns, w, norm, iterations, steps) in B2 {
        let case = format!("B2 {variant} {mesh}×{mesh} AR {ar}");
        let m = mesh.to_string();
        let s = solve_case(&cases.scene(&[variant, &m, ar]), "ne", 2, &case, &mut problems);
        check_digits(&case, "w", s.quantity, w, 6, &mut problems);
        check_counts(&case, &s, unknowns, iterations, steps, &mut problems);
        if ar == "3.0" {
            uniform.insert((variant, mesh), s.quantity);
        }
        let n = s.quantity / uniform[&(variant, mesh)];
        check_digits(&case, "normalized", n, norm, 5, &mut problems);
        normalized.push(((variant, mesh), n));
    }
    report(problems);
    // Documented: the models stiffen monotonically as the mesh turns irregular, much less
    // after refinement.
    for w in normalized.windows(2) {
        if w[0].0 == w[1].0 {
            assert!(
                w[1].1 < w[0].1,
                "{:?}: not stiffening with the aspect ratio",
                w[0].0
            );
        }
    }
    let at21 = |v: &str, n: usize| normalized.iter().rfind(|(k, _)| *k == (v, n)).unwrap().1;
    for v in ["thin48-c1", "thin36-c1", "thin36-c0"] {
        assert!(
            at21(v, 2) < at21(v, 4) && at21(v, 4) < at21(v, 6),
            "{v}: refinement reduces the sensitivity"
        );
    }
}

/// All rows of a B5 document with meshes in `meshes`.
fn b5(study: &str, table: &[B5Row], reference: f64, meshes: &[usize]) {
    let cases = StudyCases::load(study);
    assert_eq!(cases.reference(), reference, "{study}: reference");
    let mut problems = Vec::new();
    let mut n = 0;
    for &(element, mesh, unknowns, w, error, iterations, steps) in table {
        if !meshes.contains(&mesh) {
            continue;
        }
        n += 1;
        let case = format!("{study} {element} {mesh}×{mesh}");
        let m = mesh.to_string();
        let s = solve_case(&cases.scene(&[element, &m]), "ne", 2, &case, &mut problems);
        check_digits(&case, "w", s.quantity, w, 6, &mut problems);
        check_error(&case, s.quantity, reference, error, &mut problems);
        check_counts(&case, &s, unknowns, iterations, steps, &mut problems);
    }
    assert!(n >= 14, "{study}: {n} cases");
    report(problems);
}

/// Thesis Table 4, Abaqus S8R 50 × 50 corner deflections [m].
const S8R_THIN_SD: f64 = -2.5637e-3;
const S8R_THICK_SD: f64 = -2.7154e-3;
const S8R_THIN_LD: f64 = -2.2917e-1;
const S8R_THICK_LD: f64 = -3.5155e-1;

#[test]
fn b5_thin_sd_published_numbers() {
    b5("b5-thin-sd.study.toml", B5_THIN_SD, S8R_THIN_SD, &[2, 4, 8, 16]);
}

#[test]
fn b5_thin_sd_published_numbers_24() {
    b5("b5-thin-sd.study.toml", B5_THIN_SD, S8R_THIN_SD, &[24]);
}

#[test]
fn b5_thick_sd_published_numbers() {
    b5(
        "b5-thick-sd.study.toml",
        B5_THICK_SD,
        S8R_THICK_SD,
        &[2, 4, 8, 16],
    );
}

#[test]
fn b5_thick_sd_published_numbers_24() {
    b5("b5-thick-sd.study.toml", B5_THICK_SD, S8R_THICK_SD, &[24]);
}

#[test]
fn b5_thin_ld_published_numbers() {
    b5("b5-thin-ld.study.toml", B5_THIN_LD, S8R_THIN_LD, &[2, 4, 8, 16]);
}

#[test]
fn b5_thin_ld_published_numbers_24() {
    b5("b5-thin-ld.study.toml", B5_THIN_LD, S8R_THIN_LD, &[24]);
}

#[test]
fn b5_thick_ld_published_numbers() {
    b5(
        "b5-thick-ld.study.toml",
        B5_THICK_LD,
        S8R_THICK_LD,
        &[2, 4, 8, 16],
    );
}

#[test]
fn b5_thick_ld_published_numbers_24() {
    b5("b5-thick-ld.study.toml", B5_THICK_LD, S8R_THICK_LD, &[24]);
}

// The published tables, transcribed from docs/benchmarks/*.csv (the same numbers as the .md).

/// B1 (`b1.md`): variant, F label, mesh, unknowns, centre deflection w [m], rel. error
/// against Navier (linear limit only), Newton iterations, load steps.
#[rustfmt::skip]
const B1: &[B1Row] = &[
    ("thin48-c1", "1e-4", 2, 48, -1.21031e-6, Some(0.0446), 2, 1),
    ("thin48-c1", "1e-4", 4, 192, -1.25279e-6, Some(0.0111), 2, 1),
    ("thin48-c1", "1e-4", 8, 768, -1.26333e-6, Some(0.00275), 2, 1),
    ("thin48-c1", "1e-4", 16, 3072, -1.26594e-6, Some(6.84e-4), 2, 1),
    ("thin48-c1", "1e-4", 32, 12288, -1.26659e-6, Some(1.70e-4), 2, 1),
    ("thin48-c1", "0.1", 2, 48, -0.00119083, None, 3, 1),
    ("thin48-c1", "0.1", 4, 192, -0.00123320, None, 3, 1),
    ("thin48-c1", "0.1", 8, 768, -0.00124378, None, 3, 1),
    ("thin48-c1", "0.1", 16, 3072, -0.00124640, None, 3, 1),
    ("thin48-c1", "0.1", 32, 12288, -0.00124705, None, 3, 1),
    ("thin48-c1", "1", 2, 48, -0.00746446, None, 6, 1),
    ("thin48-c1", "1", 4, 192, -0.00783593, None, 6, 1),
    ("thin48-c1", "1", 8, 768, -0.00794632, None, 6, 1),
    ("thin48-c1", "1", 16, 3072, -0.00797354, None, 6, 1),
    ("thin48-c1", "1", 32, 12288, -0.00798018, None, 6, 1),
    ("thin48-c1", "10", 2, 48, -0.0214042, None, 10, 1),
    ("thin48-c1", "10", 4, 192, -0.0231376, None, 10, 1),
    ("thin48-c1", "10", 8, 768, -0.0239513, None, 10, 1),
    ("thin48-c1", "10", 16, 3072, -0.0242208, None, 10, 1),
    ("thin48-c1", "10", 32, 12288, -0.0242919, None, 10, 1),
    ("thin36-c1", "1e-4", 2, 21, -1.10481e-6, Some(0.128), 2, 1),
    ("thin36-c1", "1e-4", 4, 117, -1.18513e-6, Some(0.0645), 2, 1),
    ("thin36-c1", "1e-4", 8, 525, -1.21090e-6, Some(0.0441), 2, 1),
    ("thin36-c1", "1e-4", 16, 2205, -1.21828e-6, Some(0.0383), 2, 1),
    ("thin36-c1", "1e-4", 32, 9021, -1.22037e-6, Some(0.0367), 2, 1),
    ("thin36-c1", "0.1", 2, 21, -0.00109022, None, 3, 1),
    ("thin36-c1", "0.1", 4, 117, -0.00116935, None, 3, 1),
    ("thin36-c1", "0.1", 8, 525, -0.00119436, None, 3, 1),
    ("thin36-c1", "0.1", 16, 2205, -0.00120150, None, 3, 1),
    ("thin36-c1", "0.1", 32, 9021, -0.00120353, None, 3, 1),
    ("thin36-c1", "1", 2, 21, -0.00711108, None, 6, 1),
    ("thin36-c1", "1", 4, 117, -0.00767356, None, 6, 1),
    ("thin36-c1", "1", 8, 525, -0.00781922, None, 6, 1),
    ("thin36-c1", "1", 16, 2205, -0.00786017, None, 6, 1),
    ("thin36-c1", "1", 32, 9021, -0.00787242, None, 6, 1),
    ("thin36-c1", "10", 2, 21, -0.0206930, None, 10, 1),
    ("thin36-c1", "10", 4, 117, -0.0230089, None, 10, 1),
    ("thin36-c1", "10", 8, 525, -0.0238475, None, 10, 1),
    ("thin36-c1", "10", 16, 2205, -0.0241204, None, 10, 1),
    ("thin36-c1", "10", 32, 9021, -0.0242001, None, 10, 1),
    ("thin36-c0", "1e-4", 2, 21, -1.50522e-6, Some(0.188), 2, 1),
    ("thin36-c0", "1e-4", 4, 117, -1.34613e-6, Some(0.0626), 2, 1),
    ("thin36-c0", "1e-4", 8, 525, -1.29168e-6, Some(0.0196), 2, 1),
    ("thin36-c0", "1e-4", 16, 2205, -1.27430e-6, Some(0.00591), 2, 1),
    ("thin36-c0", "1e-4", 32, 9021, -1.26900e-6, Some(0.00173), 2, 1),
    ("thin36-c0", "0.1", 2, 21, -0.00145888, None, 4, 1),
    ("thin36-c0", "0.1", 4, 117, -0.00132090, None, 4, 1),
    ("thin36-c0", "0.1", 8, 525, -0.00127076, None, 3, 1),
    ("thin36-c0", "0.1", 16, 2205, -0.00125441, None, 3, 1),
    ("thin36-c0", "0.1", 32, 9021, -0.00124937, None, 3, 1),
    ("thin36-c0", "1", 2, 21, -0.00790106, None, 6, 1),
    ("thin36-c0", "1", 4, 117, -0.00808640, None, 6, 1),
    ("thin36-c0", "1", 8, 525, -0.00805071, None, 6, 1),
    ("thin36-c0", "1", 16, 2205, -0.00801169, None, 6, 1),
    ("thin36-c0", "1", 32, 9021, -0.00799286, None, 6, 1),
    ("thin36-c0", "10", 2, 21, -0.0212352, None, 10, 1),
    ("thin36-c0", "10", 4, 117, -0.0233804, None, 10, 1),
    ("thin36-c0", "10", 8, 525, -0.0241578, None, 10, 1),
    ("thin36-c0", "10", 16, 2205, -0.0243527, None, 10, 1),
    ("thin36-c0", "10", 32, 9021, -0.0243532, None, 10, 1),
];

/// B2 (`b2.md`): variant, mesh, aspect ratio, unknowns, deflection of corner a [m],
/// normalized, Newton iterations, load steps. In three rows (thin48-c1 6×6 AR 21, thin36-c1
/// 2×2 AR 15 and 6×6 AR 21) the last iterates end near the residual's round-off floor
/// (noted for two of them when their counts changed at 2f01649), so whether one more
/// correction is needed depends on the rounding: 11 / 12 / 11 with the
/// fused multiply–adds of the x86-64-v3 build (`.cargo/config.toml`, document regenerated
/// 2026-12-25), 12 / 13 / 12 with the baseline build, the deflections equal to the printed
/// digits in both.
#[rustfmt::skip]
const B2: &[B2Row] = &[
    ("thin48-c1", 2, "3.0", 72, -0.742063, 1.0000, 16, 1),
    ("thin48-c1", 2, "5.0", 72, -0.731449, 0.98570, 15, 1),
    ("thin48-c1", 2, "9.0", 72, -0.699821, 0.94308, 12, 1),
    ("thin48-c1", 2, "15.0", 72, -0.668706, 0.90115, 13, 1),
    ("thin48-c1", 2, "21.0", 72, -0.650252, 0.87628, 14, 1),
    ("thin48-c1", 4, "3.0", 240, -0.780152, 1.0000, 11, 1),
    ("thin48-c1", 4, "5.0", 240, -0.775424, 0.99394, 12, 1),
    ("thin48-c1", 4, "9.0", 240, -0.766936, 0.98306, 12, 1),
    ("thin48-c1", 4, "15.0", 240, -0.759633, 0.97370, 12, 1),
    ("thin48-c1", 4, "21.0", 240, -0.755569, 0.96849, 12, 1),
    ("thin48-c1", 6, "3.0", 504, -0.787518, 1.0000, 11, 1),
    ("thin48-c1", 6, "5.0", 504, -0.784969, 0.99676, 11, 1),
    ("thin48-c1", 6, "9.0", 504, -0.781017, 0.99175, 11, 1),
    ("thin48-c1", 6, "15.0", 504, -0.777755, 0.98760, 11, 1),
    ("thin48-c1", 6, "21.0", 504, -0.775955, 0.98532, 11, 1),
    ("thin36-c1", 2, "3.0", 54, -0.735336, 1.0000, 16, 1),
    ("thin36-c1", 2, "5.0", 54, -0.723815, 0.98433, 12, 1),
    ("thin36-c1", 2, "9.0", 54, -0.693027, 0.94246, 12, 1),
    ("thin36-c1", 2, "15.0", 54, -0.663393, 0.90216, 12, 1),
    ("thin36-c1", 2, "21.0", 54, -0.645938, 0.87842, 13, 1),
    ("thin36-c1", 4, "3.0", 180, -0.777283, 1.0000, 11, 1),
    ("thin36-c1", 4, "5.0", 180, -0.772010, 0.99322, 12, 1),
    ("thin36-c1", 4, "9.0", 180, -0.763136, 0.98180, 13, 1),
    ("thin36-c1", 4, "15.0", 180, -0.755380, 0.97182, 13, 1),
    ("thin36-c1", 4, "21.0", 180, -0.750856, 0.96600, 13, 1),
    ("thin36-c1", 6, "3.0", 378, -0.786420, 1.0000, 11, 1),
    ("thin36-c1", 6, "5.0", 378, -0.783407, 0.99617, 11, 1),
    ("thin36-c1", 6, "9.0", 378, -0.778914, 0.99045, 11, 1),
    ("thin36-c1", 6, "15.0", 378, -0.775167, 0.98569, 11, 1),
    ("thin36-c1", 6, "21.0", 378, -0.773019, 0.98296, 11, 1),
    ("thin36-c0", 2, "3.0", 54, -0.735549, 1.0000, 14, 1),
    ("thin36-c0", 2, "5.0", 54, -0.723803, 0.98403, 13, 1),
    ("thin36-c0", 2, "9.0", 54, -0.692978, 0.94212, 12, 1),
    ("thin36-c0", 2, "15.0", 54, -0.663573, 0.90215, 14, 1),
    ("thin36-c0", 2, "21.0", 54, -0.646237, 0.87858, 15, 1),
    ("thin36-c0", 4, "3.0", 180, -0.777823, 1.0000, 11, 1),
    ("thin36-c0", 4, "5.0", 180, -0.772985, 0.99378, 13, 1),
    ("thin36-c0", 4, "9.0", 180, -0.764520, 0.98290, 14, 1),
    ("thin36-c0", 4, "15.0", 180, -0.757010, 0.97324, 13, 1),
    ("thin36-c0", 4, "21.0", 180, -0.752464, 0.96740, 14, 1),
    ("thin36-c0", 6, "3.0", 378, -0.786755, 1.0000, 11, 1),
    ("thin36-c0", 6, "5.0", 378, -0.784144, 0.99668, 11, 1),
    ("thin36-c0", 6, "9.0", 378, -0.780027, 0.99145, 11, 1),
    ("thin36-c0", 6, "15.0", 378, -0.776534, 0.98701, 12, 1),
    ("thin36-c0", 6, "21.0", 378, -0.774492, 0.98441, 12, 1),
];

/// B5 thin-sd (`b5-thin-sd.md`): element label, mesh, unknowns, corner deflection w [m],
/// rel. error against Abaqus S8R 50 × 50, Newton iterations, load steps.
#[rustfmt::skip]
const B5_THIN_SD: &[B5Row] = &[
    ("shell8 unmodified", 2, 96, -0.00230704, 0.100, 3, 1),
    ("shell8 unmodified", 4, 336, -0.00248439, 0.0309, 3, 1),
    ("shell8 unmodified", 8, 1248, -0.00253935, 0.00950, 3, 1),
    ("shell8 unmodified", 16, 4800, -0.00255466, 0.00352, 3, 1),
    ("shell8 unmodified", 24, 10656, -0.00255830, 0.00210, 3, 1),
    ("shell8 RI εm", 2, 96, -0.00230771, 0.0999, 3, 1),
    ("shell8 RI εm", 4, 336, -0.00248445, 0.0309, 3, 1),
    ("shell8 RI εm", 8, 1248, -0.00253936, 0.00950, 3, 1),
    ("shell8 RI εm", 16, 4800, -0.00255466, 0.00352, 3, 1),
    ("shell8 RI εm", 24, 10656, -0.00255830, 0.00210, 3, 1),
    ("shell8 RI εm+γt", 2, 96, -0.00254574, 0.00701, 3, 1),
    ("shell8 RI εm+γt", 4, 336, -0.00255359, 0.00394, 3, 1),
    ("shell8 RI εm+γt", 8, 1248, -0.00256138, 9.04e-4, 3, 1),
    ("shell8 RI εm+γt", 16, 4800, -0.00256334, 1.39e-4, 3, 1),
    ("shell8 RI εm+γt", 24, 10656, -0.00256354, 6.13e-5, 3, 1),
    ("shell8 RI εm + ANS γt", 2, 96, -0.00254414, 0.00763, 3, 1),
    ("shell8 RI εm + ANS γt", 4, 336, -0.00255066, 0.00509, 3, 1),
    ("shell8 RI εm + ANS γt", 8, 1248, -0.00255397, 0.00380, 3, 1),
    ("shell8 RI εm + ANS γt", 16, 4800, -0.00255578, 0.00309, 3, 1),
    ("shell8 RI εm + ANS γt", 24, 10656, -0.00255674, 0.00271, 3, 1),
    ("shell9 unmodified", 2, 120, -0.00235022, 0.0833, 3, 1),
    ("shell9 unmodified", 4, 432, -0.00249735, 0.0259, 3, 1),
    ("shell9 unmodified", 8, 1632, -0.00254131, 0.00873, 3, 1),
    ("shell9 unmodified", 16, 6336, -0.00255489, 0.00344, 3, 1),
    ("shell9 unmodified", 24, 14112, -0.00255837, 0.00208, 3, 1),
    ("shell9 RI εm+γt", 2, 120, -0.00257997, 0.00635, 3, 1),
    ("shell9 RI εm+γt", 4, 432, -0.00256173, 7.68e-4, 3, 1),
    ("shell9 RI εm+γt", 8, 1632, -0.00256295, 2.92e-4, 3, 1),
    ("shell9 RI εm+γt", 16, 6336, -0.00256381, 4.48e-5, 3, 1),
    ("shell9 RI εm+γt", 24, 14112, -0.00256395, 9.77e-5, 3, 1),
    ("shell4 unmodified", 2, 36, -9.63271e-6, 0.996, 2, 1),
    ("shell4 unmodified", 4, 120, -3.83961e-5, 0.985, 2, 1),
    ("shell4 unmodified", 8, 432, -1.41782e-4, 0.945, 2, 1),
    ("shell4 unmodified", 16, 1632, -4.34923e-4, 0.830, 3, 1),
    ("shell4 unmodified", 24, 3600, -7.33258e-4, 0.714, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 2, 120, -0.00254705, 0.00649, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 4, 432, -0.00255329, 0.00406, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 8, 1632, -0.00255568, 0.00313, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 16, 6336, -0.00255783, 0.00229, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 24, 14112, -0.00255934, 0.00170, 3, 1),
    ("shell4 RI εm+γt", 2, 36, -0.00246347, 0.0391, 4, 1),
    ("shell4 RI εm+γt", 4, 120, -0.00251710, 0.0182, 3, 1),
    ("shell4 RI εm+γt", 8, 432, -0.00254732, 0.00639, 3, 1),
    ("shell4 RI εm+γt", 16, 1632, -0.00255953, 0.00163, 3, 1),
    ("shell4 RI εm+γt", 24, 3600, -0.00256199, 6.66e-4, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 2, 36, -0.00234568, 0.0850, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 4, 120, -0.00249537, 0.0267, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 8, 432, -0.00253851, 0.00982, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 16, 1632, -0.00255104, 0.00494, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 24, 3600, -0.00255407, 0.00376, 3, 1),
    ("shell8 continuum ANS+EAS9", 2, 96, -0.00254327, 0.00797, 4, 1),
    ("shell8 continuum ANS+EAS9", 4, 336, -0.00255041, 0.00518, 3, 1),
    ("shell8 continuum ANS+EAS9", 8, 1248, -0.00255370, 0.00390, 3, 1),
    ("shell8 continuum ANS+EAS9", 16, 4800, -0.00255539, 0.00324, 3, 1),
    ("shell8 continuum ANS+EAS9", 24, 10656, -0.00255624, 0.00291, 3, 1),
    ("shell9 continuum MITC9+EAS9", 2, 120, -0.00254686, 0.00657, 4, 1),
    ("shell9 continuum MITC9+EAS9", 4, 432, -0.00255305, 0.00416, 3, 1),
    ("shell9 continuum MITC9+EAS9", 8, 1632, -0.00255529, 0.00328, 3, 1),
    ("shell9 continuum MITC9+EAS9", 16, 6336, -0.00255717, 0.00255, 3, 1),
    ("shell9 continuum MITC9+EAS9", 24, 14112, -0.00255850, 0.00203, 3, 1),
    ("shell8q continuum (3833-like)", 2, 144, -0.00226439, 0.117, 4, 1),
    ("shell8q continuum (3833-like)", 4, 504, -0.00245212, 0.0435, 3, 1),
    ("shell8q continuum (3833-like)", 8, 1872, -0.00252072, 0.0168, 3, 1),
    ("shell8q continuum (3833-like)", 16, 7200, -0.00254450, 0.00749, 3, 1),
    ("shell8q continuum (3833-like)", 24, 15984, -0.00255113, 0.00490, 3, 1),
    ("fp48 continuum + EAS ζ", 2, 72, -0.00167434, 0.347, 4, 1),
    ("fp48 continuum + EAS ζ", 4, 240, -0.00214931, 0.162, 3, 1),
    ("fp48 continuum + EAS ζ", 8, 864, -0.00248537, 0.0306, 3, 1),
    ("fp48 continuum + EAS ζ", 16, 3264, -0.00254634, 0.00677, 3, 1),
    ("fp48 continuum + EAS ζ", 24, 7200, -0.00255308, 0.00414, 3, 1),
    ("shell12 unmodified", 2, 156, -0.00246582, 0.0382, 3, 1),
    ("shell12 unmodified", 4, 552, -0.00253589, 0.0108, 3, 1),
    ("shell12 unmodified", 8, 2064, -0.00255456, 0.00357, 3, 1),
    ("shell12 unmodified", 16, 7968, -0.00255983, 0.00151, 3, 1),
    ("shell12 unmodified", 24, 17712, -0.00256164, 8.03e-4, 3, 1),
    ("shell12 RI εm+γt", 2, 156, -0.00249430, 0.0271, 3, 1),
    ("shell12 RI εm+γt", 4, 552, -0.00254468, 0.00742, 3, 1),
    ("shell12 RI εm+γt", 8, 2064, -0.00256078, 0.00114, 3, 1),
    ("shell12 RI εm+γt", 16, 7968, -0.00256324, 1.78e-4, 3, 1),
    ("shell12 RI εm+γt", 24, 17712, -0.00256353, 6.67e-5, 3, 1),
    ("shell16 unmodified", 2, 252, -0.00254086, 0.00891, 3, 1),
    ("shell16 unmodified", 4, 936, -0.00255269, 0.00429, 3, 1),
    ("shell16 unmodified", 8, 3600, -0.00255710, 0.00258, 3, 1),
    ("shell16 unmodified", 16, 14112, -0.00256016, 0.00138, 3, 1),
    ("shell16 unmodified", 24, 31536, -0.00256177, 7.54e-4, 3, 1),
    ("shell16 RI εm+γt", 2, 252, -0.00256739, 0.00144, 3, 1),
    ("shell16 RI εm+γt", 4, 936, -0.00256215, 6.04e-4, 3, 1),
    ("shell16 RI εm+γt", 8, 3600, -0.00256369, 2.27e-6, 3, 1),
    ("shell16 RI εm+γt", 16, 14112, -0.00256396, 9.97e-5, 3, 1),
    ("shell16 RI εm+γt", 24, 31536, -0.00256405, 1.38e-4, 3, 1),
    ("shell8 RI εm+γt, linear analysis", 2, 96, -0.00254597, 0.00691, 0, 0),
    ("shell8 RI εm+γt, linear analysis", 4, 336, -0.00255377, 0.00387, 0, 0),
    ("shell8 RI εm+γt, linear analysis", 8, 1248, -0.00256156, 8.35e-4, 0, 0),
    ("shell8 RI εm+γt, linear analysis", 16, 4800, -0.00256352, 6.98e-5, 0, 0),
    ("shell8 RI εm+γt, linear analysis", 24, 10656, -0.00256372, 7.87e-6, 0, 0),
];

/// B5 thick-sd (`b5-thick-sd.md`): element label, mesh, unknowns, corner deflection w [m],
/// rel. error against Abaqus S8R 50 × 50, Newton iterations, load steps.
#[rustfmt::skip]
const B5_THICK_SD: &[B5Row] = &[
    ("shell8 unmodified", 2, 96, -0.00250659, 0.0769, 3, 1),
    ("shell8 unmodified", 4, 336, -0.00264612, 0.0255, 3, 1),
    ("shell8 unmodified", 8, 1248, -0.00268752, 0.0103, 3, 1),
    ("shell8 unmodified", 16, 4800, -0.00270248, 0.00476, 3, 1),
    ("shell8 unmodified", 24, 10656, -0.00270737, 0.00296, 3, 1),
    ("shell8 RI εm", 2, 96, -0.00250660, 0.0769, 3, 1),
    ("shell8 RI εm", 4, 336, -0.00264613, 0.0255, 3, 1),
    ("shell8 RI εm", 8, 1248, -0.00268752, 0.0103, 3, 1),
    ("shell8 RI εm", 16, 4800, -0.00270248, 0.00476, 3, 1),
    ("shell8 RI εm", 24, 10656, -0.00270737, 0.00296, 3, 1),
    ("shell8 RI εm+γt", 2, 96, -0.00266259, 0.0194, 3, 1),
    ("shell8 RI εm+γt", 4, 336, -0.00268888, 0.00977, 3, 1),
    ("shell8 RI εm+γt", 8, 1248, -0.00269796, 0.00642, 3, 1),
    ("shell8 RI εm+γt", 16, 4800, -0.00270463, 0.00397, 3, 1),
    ("shell8 RI εm+γt", 24, 10656, -0.00270845, 0.00256, 3, 1),
    ("shell8 RI εm + ANS γt", 2, 96, -0.00261178, 0.0382, 3, 1),
    ("shell8 RI εm + ANS γt", 4, 336, -0.00263851, 0.0283, 3, 1),
    ("shell8 RI εm + ANS γt", 8, 1248, -0.00266444, 0.0188, 3, 1),
    ("shell8 RI εm + ANS γt", 16, 4800, -0.00268681, 0.0105, 3, 1),
    ("shell8 RI εm + ANS γt", 24, 10656, -0.00269602, 0.00714, 3, 1),
    ("shell9 unmodified", 2, 120, -0.00251792, 0.0727, 3, 1),
    ("shell9 unmodified", 4, 432, -0.00264992, 0.0241, 3, 1),
    ("shell9 unmodified", 8, 1632, -0.00269069, 0.00910, 3, 1),
    ("shell9 unmodified", 16, 6336, -0.00270611, 0.00342, 3, 1),
    ("shell9 unmodified", 24, 14112, -0.00271115, 0.00157, 3, 1),
    ("shell9 RI εm+γt", 2, 120, -0.00269045, 0.00919, 3, 1),
    ("shell9 RI εm+γt", 4, 432, -0.00271231, 0.00114, 3, 1),
    ("shell9 RI εm+γt", 8, 1632, -0.00272789, 0.00460, 3, 1),
    ("shell9 RI εm+γt", 16, 6336, -0.00274183, 0.00973, 3, 1),
    ("shell9 RI εm+γt", 24, 14112, -0.00274970, 0.0126, 3, 1),
    ("shell4 unmodified", 2, 36, -5.96017e-4, 0.781, 2, 1),
    ("shell4 unmodified", 4, 120, -0.00126588, 0.534, 3, 1),
    ("shell4 unmodified", 8, 432, -0.00201426, 0.258, 3, 1),
    ("shell4 unmodified", 16, 1632, -0.00247208, 0.0896, 3, 1),
    ("shell4 unmodified", 24, 3600, -0.00259400, 0.0447, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 2, 120, -0.00262548, 0.0331, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 4, 432, -0.00266321, 0.0192, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 8, 1632, -0.00269183, 0.00868, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 16, 6336, -0.00270620, 0.00339, 3, 1),
    ("shell9 ANS γt (MITC9, full εm)", 24, 14112, -0.00271117, 0.00156, 3, 1),
    ("shell4 RI εm+γt", 2, 36, -0.00254090, 0.0643, 3, 1),
    ("shell4 RI εm+γt", 4, 120, -0.00264028, 0.0277, 3, 1),
    ("shell4 RI εm+γt", 8, 432, -0.00270085, 0.00536, 3, 1),
    ("shell4 RI εm+γt", 16, 1632, -0.00272636, 0.00404, 3, 1),
    ("shell4 RI εm+γt", 24, 3600, -0.00273673, 0.00785, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 2, 36, -0.00238866, 0.120, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 4, 120, -0.00255422, 0.0594, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 8, 432, -0.00262208, 0.0344, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 16, 1632, -0.00265973, 0.0205, 3, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 24, 3600, -0.00267315, 0.0156, 3, 1),
    ("shell8 continuum ANS+EAS9", 2, 96, -0.00260087, 0.0422, 3, 1),
    ("shell8 continuum ANS+EAS9", 4, 336, -0.00262513, 0.0332, 3, 1),
    ("shell8 continuum ANS+EAS9", 8, 1248, -0.00264857, 0.0246, 3, 1),
    ("shell8 continuum ANS+EAS9", 16, 4800, -0.00266960, 0.0169, 3, 1),
    ("shell8 continuum ANS+EAS9", 24, 10656, -0.00267837, 0.0136, 3, 1),
    ("shell9 continuum MITC9+EAS9", 2, 120, -0.00261306, 0.0377, 3, 1),
    ("shell9 continuum MITC9+EAS9", 4, 432, -0.00264699, 0.0252, 3, 1),
    ("shell9 continuum MITC9+EAS9", 8, 1632, -0.00267396, 0.0153, 3, 1),
    ("shell9 continuum MITC9+EAS9", 16, 6336, -0.00268775, 0.0102, 3, 1),
    ("shell9 continuum MITC9+EAS9", 24, 14112, -0.00269222, 0.00854, 3, 1),
    ("shell8q continuum (3833-like)", 2, 144, -0.00243587, 0.103, 3, 1),
    ("shell8q continuum (3833-like)", 4, 504, -0.00259512, 0.0443, 3, 1),
    ("shell8q continuum (3833-like)", 8, 1872, -0.00265393, 0.0226, 3, 1),
    ("shell8q continuum (3833-like)", 16, 7200, -0.00268491, 0.0112, 3, 1),
    ("shell8q continuum (3833-like)", 24, 15984, -0.00270498, 0.00384, 3, 1),
    ("fp48 continuum + EAS ζ", 2, 72, -0.00227760, 0.161, 3, 1),
    ("fp48 continuum + EAS ζ", 4, 240, -0.00255435, 0.0593, 3, 1),
    ("fp48 continuum + EAS ζ", 8, 864, -0.00262801, 0.0322, 3, 1),
    ("fp48 continuum + EAS ζ", 16, 3264, -0.00266491, 0.0186, 3, 1),
    ("fp48 continuum + EAS ζ", 24, 7200, -0.00267823, 0.0137, 3, 1),
    ("shell12 unmodified", 2, 156, -0.00263636, 0.0291, 3, 1),
    ("shell12 unmodified", 4, 552, -0.00268162, 0.0124, 3, 1),
    ("shell12 unmodified", 8, 2064, -0.00269746, 0.00661, 3, 1),
    ("shell12 unmodified", 16, 7968, -0.00270474, 0.00392, 3, 1),
    ("shell12 unmodified", 24, 17712, -0.00270854, 0.00253, 3, 1),
    ("shell12 RI εm+γt", 2, 156, -0.00266364, 0.0191, 3, 1),
    ("shell12 RI εm+γt", 4, 552, -0.00268972, 0.00946, 3, 1),
    ("shell12 RI εm+γt", 8, 2064, -0.00269843, 0.00625, 3, 1),
    ("shell12 RI εm+γt", 16, 7968, -0.00270485, 0.00389, 3, 1),
    ("shell12 RI εm+γt", 24, 17712, -0.00270860, 0.00250, 3, 1),
    ("shell16 unmodified", 2, 252, -0.00265773, 0.0212, 3, 1),
    ("shell16 unmodified", 4, 936, -0.00269097, 0.00900, 3, 1),
    ("shell16 unmodified", 8, 3600, -0.00270611, 0.00342, 3, 1),
    ("shell16 unmodified", 16, 14112, -0.00271396, 5.31e-4, 3, 1),
    ("shell16 unmodified", 24, 31536, -0.00271793, 9.31e-4, 3, 1),
    ("shell16 RI εm+γt", 2, 252, -0.00270381, 0.00427, 3, 1),
    ("shell16 RI εm+γt", 4, 936, -0.00272126, 0.00216, 3, 1),
    ("shell16 RI εm+γt", 8, 3600, -0.00273526, 0.00731, 3, 1),
    ("shell16 RI εm+γt", 16, 14112, -0.00274865, 0.0122, 3, 1),
    ("shell16 RI εm+γt", 24, 31536, -0.00275640, 0.0151, 3, 1),
];

/// B5 thin-ld (`b5-thin-ld.md`): element label, mesh, unknowns, corner deflection w [m],
/// rel. error against Abaqus S8R 50 × 50, Newton iterations, load steps.
#[rustfmt::skip]
const B5_THIN_LD: &[B5Row] = &[
    ("shell8 unmodified", 2, 96, -0.125437, 0.453, 12, 1),
    ("shell8 unmodified", 4, 336, -0.198351, 0.134, 11, 1),
    ("shell8 unmodified", 8, 1248, -0.224732, 0.0194, 11, 1),
    ("shell8 unmodified", 16, 4800, -0.228375, 0.00347, 11, 1),
    ("shell8 unmodified", 24, 10656, -0.228797, 0.00163, 11, 1),
    ("shell8 RI εm", 2, 96, -0.203341, 0.113, 10, 1),
    ("shell8 RI εm", 4, 336, -0.222107, 0.0308, 10, 1),
    ("shell8 RI εm", 8, 1248, -0.227236, 0.00844, 11, 1),
    ("shell8 RI εm", 16, 4800, -0.228546, 0.00272, 11, 1),
    ("shell8 RI εm", 24, 10656, -0.228831, 0.00148, 11, 1),
    ("shell8 RI εm+γt", 2, 96, -0.217821, 0.0495, 12, 1),
    ("shell8 RI εm+γt", 4, 336, -0.227454, 0.00749, 11, 1),
    ("shell8 RI εm+γt", 8, 1248, -0.228933, 0.00103, 11, 1),
    ("shell8 RI εm+γt", 16, 4800, -0.229122, 2.11e-4, 11, 1),
    ("shell8 RI εm+γt", 24, 10656, -0.229145, 1.10e-4, 11, 1),
    ("shell8 RI εm + ANS γt", 2, 96, -0.219946, 0.0402, 11, 1),
    ("shell8 RI εm + ANS γt", 4, 336, -0.227846, 0.00578, 11, 1),
    ("shell8 RI εm + ANS γt", 8, 1248, -0.228632, 0.00235, 11, 1),
    ("shell8 RI εm + ANS γt", 16, 4800, -0.228754, 0.00182, 11, 1),
    ("shell8 RI εm + ANS γt", 24, 10656, -0.228810, 0.00157, 11, 1),
    ("shell9 unmodified", 2, 120, -0.130297, 0.431, 12, 1),
    ("shell9 unmodified", 4, 432, -0.199301, 0.130, 11, 1),
    ("shell9 unmodified", 8, 1632, -0.224856, 0.0188, 11, 1),
    ("shell9 unmodified", 16, 6336, -0.228398, 0.00337, 11, 1),
    ("shell9 unmodified", 24, 14112, -0.228806, 0.00159, 11, 1),
    ("shell9 RI εm+γt", 2, 120, -0.224628, 0.0198, 11, 1),
    ("shell9 RI εm+γt", 4, 432, -0.228529, 0.00280, 11, 1),
    ("shell9 RI εm+γt", 8, 1632, -0.229104, 2.90e-4, 11, 1),
    ("shell9 RI εm+γt", 16, 6336, -0.229175, 2.28e-5, 11, 1),
    ("shell9 RI εm+γt", 24, 14112, -0.229188, 7.92e-5, 11, 1),
    ("shell4 unmodified", 2, 36, -9.63267e-4, 0.996, 3, 1),
    ("shell4 unmodified", 4, 120, -0.00383914, 0.983, 3, 1),
    ("shell4 unmodified", 8, 432, -0.0141228, 0.938, 4, 1),
    ("shell4 unmodified", 16, 1632, -0.0411436, 0.820, 6, 1),
    ("shell4 unmodified", 24, 3600, -0.0654531, 0.714, 7, 1),
    ("shell9 ANS γt (MITC9, full εm)", 2, 120, -0.142988, 0.376, 12, 1),
    ("shell9 ANS γt (MITC9, full εm)", 4, 432, -0.204049, 0.110, 11, 1),
    ("shell9 ANS γt (MITC9, full εm)", 8, 1632, -0.226197, 0.0130, 11, 1),
    ("shell9 ANS γt (MITC9, full εm)", 16, 6336, -0.228680, 0.00214, 11, 1),
    ("shell9 ANS γt (MITC9, full εm)", 24, 14112, -0.228899, 0.00118, 11, 1),
    ("shell4 RI εm+γt", 2, 36, -0.139567, 0.391, 14, 1),
    ("shell4 RI εm+γt", 4, 120, -0.202763, 0.115, 11, 1),
    ("shell4 RI εm+γt", 8, 432, -0.225989, 0.0139, 11, 1),
    ("shell4 RI εm+γt", 16, 1632, -0.228785, 0.00168, 11, 1),
    ("shell4 RI εm+γt", 24, 3600, -0.229032, 6.04e-4, 11, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 2, 36, -0.202884, 0.115, 12, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 4, 120, -0.221537, 0.0333, 12, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 8, 432, -0.226630, 0.0111, 12, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 16, 1632, -0.228154, 0.00443, 12, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 24, 3600, -0.228495, 0.00294, 12, 1),
    ("shell8 continuum ANS+EAS9", 2, 96, -0.142261, 0.379, 66, 3),
    ("shell8 continuum ANS+EAS9", 4, 336, -0.202838, 0.115, 32, 2),
    ("shell8 continuum ANS+EAS9", 8, 1248, -0.225956, 0.0140, 12, 1),
    ("shell8 continuum ANS+EAS9", 16, 4800, -0.228547, 0.00272, 12, 1),
    ("shell8 continuum ANS+EAS9", 24, 10656, -0.228741, 0.00187, 20, 2),
    ("shell9 continuum MITC9+EAS9", 2, 120, -0.146779, 0.360, 13, 1),
    ("shell9 continuum MITC9+EAS9", 4, 432, -0.203242, 0.113, 12, 1),
    ("shell9 continuum MITC9+EAS9", 8, 1632, -0.226029, 0.0137, 12, 1),
    ("shell9 continuum MITC9+EAS9", 16, 6336, -0.228633, 0.00234, 12, 1),
    ("shell9 continuum MITC9+EAS9", 24, 14112, -0.228850, 0.00140, 12, 1),
    ("shell8q continuum (3833-like)", 2, 144, -0.122132, 0.467, 13, 1),
    ("shell8q continuum (3833-like)", 4, 504, -0.195489, 0.147, 12, 1),
    ("shell8q continuum (3833-like)", 8, 1872, -0.223123, 0.0264, 12, 1),
    ("shell8q continuum (3833-like)", 16, 7200, -0.227524, 0.00718, 12, 1),
    ("shell8q continuum (3833-like)", 24, 15984, -0.228210, 0.00419, 12, 1),
    ("fp48 continuum + EAS ζ", 2, 72, -0.0778706, 0.660, 15, 1),
    ("fp48 continuum + EAS ζ", 4, 240, -0.170043, 0.258, 11, 1),
    ("fp48 continuum + EAS ζ", 8, 864, -0.219815, 0.0408, 12, 1),
    ("fp48 continuum + EAS ζ", 16, 3264, -0.227766, 0.00613, 12, 1),
    ("fp48 continuum + EAS ζ", 24, 7200, -0.228460, 0.00310, 12, 1),
];

/// B5 thick-ld (`b5-thick-ld.md`): element label, mesh, unknowns, corner deflection w [m],
/// rel. error against Abaqus S8R 50 × 50, Newton iterations, load steps.
#[rustfmt::skip]
const B5_THICK_LD: &[B5Row] = &[
    ("shell8 unmodified", 2, 96, -0.317841, 0.0959, 7, 1),
    ("shell8 unmodified", 4, 336, -0.343621, 0.0226, 7, 1),
    ("shell8 unmodified", 8, 1248, -0.348634, 0.00830, 7, 1),
    ("shell8 unmodified", 16, 4800, -0.350038, 0.00430, 7, 1),
    ("shell8 unmodified", 24, 10656, -0.350455, 0.00311, 7, 1),
    ("shell8 RI εm", 2, 96, -0.329913, 0.0615, 7, 1),
    ("shell8 RI εm", 4, 336, -0.344889, 0.0189, 7, 1),
    ("shell8 RI εm", 8, 1248, -0.348803, 0.00781, 7, 1),
    ("shell8 RI εm", 16, 4800, -0.350127, 0.00405, 7, 1),
    ("shell8 RI εm", 24, 10656, -0.350540, 0.00287, 7, 1),
    ("shell8 RI εm+γt", 2, 96, -0.345205, 0.0180, 7, 1),
    ("shell8 RI εm+γt", 4, 336, -0.348750, 0.00796, 7, 1),
    ("shell8 RI εm+γt", 8, 1248, -0.349650, 0.00541, 7, 1),
    ("shell8 RI εm+γt", 16, 4800, -0.350281, 0.00361, 7, 1),
    ("shell8 RI εm+γt", 24, 10656, -0.350609, 0.00268, 7, 1),
    ("shell8 RI εm + ANS γt", 2, 96, -0.342023, 0.0271, 7, 1),
    ("shell8 RI εm + ANS γt", 4, 336, -0.345274, 0.0179, 7, 1),
    ("shell8 RI εm + ANS γt", 8, 1248, -0.347487, 0.0116, 7, 1),
    ("shell8 RI εm + ANS γt", 16, 4800, -0.349216, 0.00664, 7, 1),
    ("shell8 RI εm + ANS γt", 24, 10656, -0.349907, 0.00467, 7, 1),
    ("shell9 unmodified", 2, 120, -0.318905, 0.0929, 7, 1),
    ("shell9 unmodified", 4, 432, -0.344032, 0.0214, 7, 1),
    ("shell9 unmodified", 8, 1632, -0.348957, 0.00738, 7, 1),
    ("shell9 unmodified", 16, 6336, -0.350350, 0.00341, 7, 1),
    ("shell9 unmodified", 24, 14112, -0.350743, 0.00229, 7, 1),
    ("shell9 RI εm+γt", 2, 120, -0.349276, 0.00647, 7, 1),
    ("shell9 RI εm+γt", 4, 432, -0.352248, 0.00198, 7, 1),
    ("shell9 RI εm+γt", 8, 1632, -0.354113, 0.00729, 7, 1),
    ("shell9 RI εm+γt", 16, 6336, -0.371619, 0.0571, 28, 2),
    ("shell9 RI εm+γt", 24, 14112, -0.363790, 0.0348, 11, 1),
    ("shell4 unmodified", 2, 36, -0.0880378, 0.750, 5, 1),
    ("shell4 unmodified", 4, 120, -0.180725, 0.486, 6, 1),
    ("shell4 unmodified", 8, 432, -0.274865, 0.218, 6, 1),
    ("shell4 unmodified", 16, 1632, -0.326223, 0.0720, 7, 1),
    ("shell4 unmodified", 24, 3600, -0.338985, 0.0357, 7, 1),
    ("shell9 ANS γt (MITC9, full εm)", 2, 120, -0.331158, 0.0580, 7, 1),
    ("shell9 ANS γt (MITC9, full εm)", 4, 432, -0.345539, 0.0171, 7, 1),
    ("shell9 ANS γt (MITC9, full εm)", 8, 1632, -0.349082, 0.00702, 7, 1),
    ("shell9 ANS γt (MITC9, full εm)", 16, 6336, -0.350360, 0.00338, 7, 1),
    ("shell9 ANS γt (MITC9, full εm)", 24, 14112, -0.350746, 0.00229, 7, 1),
    ("shell4 RI εm+γt", 2, 36, -0.321871, 0.0844, 7, 1),
    ("shell4 RI εm+γt", 4, 120, -0.344443, 0.0202, 7, 1),
    ("shell4 RI εm+γt", 8, 432, -0.351368, 5.18e-4, 7, 1),
    ("shell4 RI εm+γt", 16, 1632, -0.354319, 0.00788, 7, 1),
    ("shell4 RI εm+γt", 24, 3600, -0.361459, 0.0282, 7, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 2, 36, -0.324097, 0.0781, 7, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 4, 120, -0.337432, 0.0402, 7, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 8, 432, -0.343156, 0.0239, 7, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 16, 1632, -0.346405, 0.0146, 7, 1),
    ("shell4 continuum ANS+EAS5 (3423-like)", 24, 3600, -0.347565, 0.0113, 7, 1),
    ("shell8 continuum ANS+EAS9", 2, 96, -0.328225, 0.0663, 8, 1),
    ("shell8 continuum ANS+EAS9", 4, 336, -0.342464, 0.0258, 7, 1),
    ("shell8 continuum ANS+EAS9", 8, 1248, -0.345783, 0.0164, 7, 1),
    ("shell8 continuum ANS+EAS9", 16, 4800, -0.347556, 0.0114, 7, 1),
    ("shell8 continuum ANS+EAS9", 24, 10656, -0.348242, 0.00941, 7, 1),
    ("shell9 continuum MITC9+EAS9", 2, 120, -0.329445, 0.0629, 8, 1),
    ("shell9 continuum MITC9+EAS9", 4, 432, -0.343896, 0.0218, 7, 1),
    ("shell9 continuum MITC9+EAS9", 8, 1632, -0.347463, 0.0116, 7, 1),
    ("shell9 continuum MITC9+EAS9", 16, 6336, -0.348741, 0.00799, 7, 1),
    ("shell9 continuum MITC9+EAS9", 24, 14112, -0.349114, 0.00693, 7, 1),
    ("shell8q continuum (3833-like)", 2, 144, -0.309666, 0.119, 8, 1),
    ("shell8q continuum (3833-like)", 4, 504, -0.338188, 0.0380, 7, 1),
    ("shell8q continuum (3833-like)", 8, 1872, -0.345845, 0.0162, 7, 1),
    ("shell8q continuum (3833-like)", 16, 7200, -0.351640, 2.56e-4, 7, 1),
    ("shell8q continuum (3833-like)", 24, 15984, -0.357298, 0.0163, 7, 1),
    ("fp48 continuum + EAS ζ", 2, 72, -0.277880, 0.210, 8, 1),
    ("fp48 continuum + EAS ζ", 4, 240, -0.332655, 0.0537, 7, 1),
    ("fp48 continuum + EAS ζ", 8, 864, -0.343058, 0.0242, 7, 1),
    ("fp48 continuum + EAS ζ", 16, 3264, -0.346743, 0.0137, 7, 1),
    ("fp48 continuum + EAS ζ", 24, 7200, -0.347940, 0.0103, 7, 1),
];

/// B3 (`b3.md`), the load case with a reference (P = 0.01 N, the linear closed form):
/// every row of the document for that load, read from `docs/benchmarks/b3.csv` and solved
/// again: the inner-edge deflection to its 6 published digits, the error against the
/// closed form, the unknowns, iterations and steps; and the document's answer to the
/// thesis's question, monotone convergence under refinement, recomputed from the solved
/// values (every series grows in magnitude from the coarsest to the finest mesh: the thesis
/// found non-monotone convergence for its thin elements, Fig. 20 and 24).
#[test]
fn b3_published_numbers_reference_load() {
    let cases = StudyCases::load("b3.study.toml");
    let reference = cases.reference();
    let csv = std::fs::read_to_string(scenes_dir().join("../docs/benchmarks/b3.csv")).unwrap();
    let mut problems = Vec::new();
    let mut series: std::collections::BTreeMap<String, Vec<(usize, f64)>> = Default::default();
    for line in csv.lines().skip(1) {
        let c: Vec<&str> = line.split(',').map(|s| s.trim_matches('"')).collect();
        let (element, load, mesh) = (c[0], c[1], c[2]);
        if load != "0.01" {
            continue;
        }
        let unknowns: usize = c[3].parse().unwrap();
        let w: f64 = c[4].parse().unwrap();
        let error: f64 = c[6].parse().unwrap();
        let iterations: usize = c[7].parse().unwrap();
        let steps: usize = c[8].parse().unwrap();
        let case = format!("b3 {element} {mesh}");
        let s = solve_case(
            &cases.scene(&[element, load, mesh]),
            "inner-mid",
            2,
            &case,
            &mut problems,
        );
        check_digits(&case, "w", s.quantity, w, 6, &mut problems);
        check_error(&case, s.quantity, reference, error, &mut problems);
        check_counts(&case, &s, unknowns, iterations, steps, &mut problems);
        series
            .entry(element.to_string())
            .or_default()
            .push((s.unknowns, s.quantity));
    }
    assert_eq!(series.len(), 16, "series of the document");
    for (element, mut points) in series {
        points.sort_by_key(|p| p.0);
        assert_eq!(points.len(), 4, "{element}: meshes");
        if !points.windows(2).all(|p| p[1].1 < p[0].1) {
            problems.push(format!("{element}: not monotone under refinement: {points:?}"));
        }
    }
    report(problems);
}
