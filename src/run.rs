//! `ancf run`: solve a scene and write `result.json` and a `.vtu` of the deformed shape.

use crate::output::vtu::VtuGrid;
use crate::scene::{BuiltScene, SceneFile};
use ancf_core::interpolation::Functional;
use ancf_core::model::Model;
use ancf_core::nalgebra::Vector3;
use ancf_core::system::StaticSystem;
use ancf_solvers::{
    solve_linear, solve_static_controlled, LinearSolverError, LinearStaticError, LinearStaticReport,
    Progress, SolveControl, SolveError, SolveErrorKind, SolveReport, StaticSolution,
};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Displacement of a named point.
#[derive(Clone, Debug, Serialize)]
pub struct PointResult {
    pub node: usize,
    pub reference: [f64; 3],
    pub displacement: [f64; 3],
}

/// Seconds spent in each phase.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RunTimings {
    pub build: f64,
    pub solve: f64,
    pub element_evaluation: f64,
    pub assembly_scatter: f64,
    pub factorization_and_solve: f64,
    pub output: f64,
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Written before the solve starts: a `result.json` still saying so belongs to a run
    /// that was killed (or is still going).
    Running,
    /// The full load was reached (nonlinear equilibrium to the requested tolerances; for
    /// `analysis = "linear"`, the linear system solved to its backward-error tolerance — not
    /// nonlinear equilibrium).
    Converged,
    /// The solve stopped with an error; the state is the last converged one.
    Failed,
    /// The solve was interrupted (SIGINT); the state is the last converged one.
    Interrupted,
}

/// A warning for the user (also printed in the summary).
#[derive(Clone, Debug, Serialize)]
pub struct RunWarning {
    /// `round_off_floor`, `unstable_equilibrium`, `lu_fallback`, `output`, …
    pub kind: String,
    pub message: String,
}

/// The content of `result.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// `running` (written before solving), `converged`, `failed` or `interrupted`.
    pub status: RunStatus,
    /// `static` (nonlinear equilibrium) or `linear` (the small-displacement solution), so
    /// that `converged` is read for what it means.
    pub analysis: String,
    /// Version of the program that wrote this file.
    pub program_version: String,
    /// `fnv1a64:` hash of the scene file's text, to tie the result to its input.
    pub scene_hash: String,
    /// The unit convention of every number below.
    pub units: String,
    pub scene: String,
    pub title: Option<String>,
    pub variant: String,
    pub elements: usize,
    pub nodes: usize,
    pub unknowns: usize,
    pub converged: bool,
    /// Load factor reached (1 when converged).
    pub load_factor: f64,
    /// The last converged load factor, whose state is reported below (equal to
    /// `load_factor`).
    pub last_converged_load_factor: f64,
    pub error: Option<String>,
    /// Everything the user must know about the result: round-off floor, unstable
    /// equilibrium, LU fallbacks, output failures.
    pub warnings: Vec<RunWarning>,
    pub points: BTreeMap<String, PointResult>,
    /// Total support reaction force on the positions (sum over fixed position coordinates);
    /// for a linear analysis, from the linearized equations (`Model::linearized_residual`).
    pub reaction_force: [f64; 3],
    /// Strain energy of the returned state; for a linear analysis the linear energy
    /// `½ Δqᵀ K₀ Δq` (`Model::linearized_energy`).
    pub elastic_energy: f64,
    pub external_work: f64,
    pub newton_iterations: usize,
    pub load_steps: usize,
    pub newton: SolveReport,
    /// `kind = "linear"`: the linear analysis's report (the accuracy of its solve and, for
    /// information, the nonlinear residual of the linear state); absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear: Option<LinearStaticReport>,
    pub timings: RunTimings,
    /// Peak resident memory of the process [bytes] (Linux `VmHWM`), if available.
    pub peak_memory_bytes: Option<u64>,
    /// The strain and stress output (`[output] fields`): maxima with their location;
    /// absent when no strain or stress field is requested (none is then computed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stress: Option<crate::stress_output::StressSummary>,
}

impl RunResult {
    /// A one-paragraph summary for the terminal.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{}: {} ({} elements, {} unknowns)\n",
            self.scene, self.variant, self.elements, self.unknowns
        );
        for (name, p) in &self.points {
            s += &format!(
                "  {name}: displacement = [{:.6e}, {:.6e}, {:.6e}] (scene length unit)\n",
                p.displacement[0], p.displacement[1], p.displacement[2]
            );
        }
        if let Some(l) = &self.linear {
            s += &format!(
                "  linear analysis: solved with one factorization (relative residual of the linear \
                 system {:.1e}), {:.3} s; the linear state's nonlinear residual is {:.2e} of the load \
                 (small-displacement answer: run kind = \"static\" for the nonlinear one)\n",
                l.linear_residual,
                self.timings.build + self.timings.solve + self.timings.output,
                l.relative_nonlinear_residual
            );
            for w in &self.warnings {
                s += &format!("  WARNING ({}): {}\n", w.kind, w.message);
            }
            if let Some(e) = &self.error {
                s += &format!("  error: {e}\n");
            }
            return s;
        }
        let status = match self.status {
            RunStatus::Converged => "converged".to_string(),
            RunStatus::Running => "running".to_string(),
            RunStatus::Failed => format!("NOT converged (reached load factor {})", self.load_factor),
            RunStatus::Interrupted => format!("INTERRUPTED at load factor {}", self.load_factor),
        };
        s += &format!(
            "  {status} in {} Newton iterations over {} load step(s), {} cut(s), {:.3} s (solve {:.3} s)\n",
            self.newton_iterations,
            self.load_steps,
            self.newton.cutbacks,
            self.timings.build + self.timings.solve + self.timings.output,
            self.timings.solve
        );
        let c = &self.newton.convergence;
        if c.relative_residual.is_finite() {
            s += &format!(
                "  final relative residual {:.2e} (tolerance {:.1e}, criterion {:?}, round-off floor ~{:.1e}){}\n",
                c.relative_residual,
                c.residual_tolerance,
                c.criterion,
                c.relative_round_off_floor,
                if c.tolerance_met { "" } else { " — TOLERANCE NOT MET" }
            );
        }
        for w in &self.warnings {
            s += &format!("  warning: {}\n", w.message);
        }
        if let Some(e) = &self.error {
            s += &format!("  error: {e}\n");
        }
        s
    }
}

/// FNV-1a (64 bit) of a text, as `fnv1a64:<16 hex digits>`.
pub fn text_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// The program version written into `result.json`.
pub const PROGRAM_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The unit note of `result.json`.
pub const UNITS_NOTE: &str = "the scene's own consistent units: lengths and displacements in its \
    length unit, forces in its force unit, energies in force × length";

/// Names global coordinate `c` of a model as `node N at (x, y, z), r_x, component y`.
pub fn coordinate_name(model: &Model, c: usize) -> String {
    let Some(v) = model.nodal_vectors().get(c / 3) else {
        return format!("coordinate {c}");
    };
    let p = model.node_reference_position(v.node);
    let component = match model.vector_frame(c / 3) {
        Some(frame) => format!(
            "local component {} (along {:?})",
            c % 3 + 1,
            frame.axes()[c % 3].as_slice()
        ),
        None => format!("component {}", ["x", "y", "z"][c % 3]),
    };
    format!(
        "node {} at ({}, {}, {}), {}, {component}",
        v.node,
        p[0],
        p[1],
        p[2],
        v.functional().name(),
    )
}

/// Names unknown `i` of a model as `node N at (x, y, z), r_x, component y`.
pub fn unknown_name(model: &Model, i: usize) -> String {
    match model.coordinate_of_unknown(i) {
        Some(c) => coordinate_name(model, c),
        None => format!("unknown {i}"),
    }
}

/// A sentence naming the unknowns (collapsed pivots) and the likely missing support.
pub fn name_unknowns(model: &Model, unknowns: &[usize]) -> String {
    if unknowns.is_empty() {
        return String::new();
    }
    let names: Vec<String> = unknowns.iter().map(|&i| unknown_name(model, i)).collect();
    let mut kinds: Vec<String> = Vec::new();
    for &i in unknowns {
        if let Some(c) = model.coordinate_of_unknown(i) {
            if let Some(v) = model.nodal_vectors().get(c / 3) {
                let k = format!("{} in {}", v.functional().name(), ["x", "y", "z"][c % 3]);
                if !kinds.contains(&k) {
                    kinds.push(k);
                }
            }
        }
    }
    format!(
        "; the free mode(s) involve {}{}; likely missing: a support fixing {}",
        names.join("; "),
        if unknowns.len() >= ancf_solvers::linear::MAX_COLLAPSED_REPORTED {
            " (first ones listed)"
        } else {
            ""
        },
        kinds.join(", ")
    )
}

/// A rigid-body motion the supports leave free (see [`free_rigid_modes`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FreeRigidMode {
    /// The motion in words, e.g. `rotation about z combined with translation in x, y`.
    pub motion: String,
    /// The free global coordinate the motion moves most (positions before slopes, the
    /// first such coordinate on ties).
    pub coordinate: usize,
}

/// The six rigid motions of a model, `δr = t + θ × (r − c)` at the positions and
/// `δr_α = θ × r_α` at the slopes, about the centroid `c` of the nodes, rotations scaled by
/// the model size so that all six are commensurate.
struct RigidMotions<'a> {
    model: &'a Model,
    centroid: [f64; 3],
    size: f64,
}

const MOTION_NAMES: [&str; 6] = [
    "translation in x",
    "translation in y",
    "translation in z",
    "rotation about x",
    "rotation about y",
    "rotation about z",
];

impl<'a> RigidMotions<'a> {
    fn new(model: &'a Model) -> Option<Self> {
        let q0 = model.reference_coordinates();
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let mut c = [0.0; 3];
        let mut count = 0.0;
        for (k, v) in model.nodal_vectors().iter().enumerate() {
            if v.functional == (0, 0, 0) {
                for a in 0..3 {
                    let x = q0[3 * k + a];
                    lo[a] = lo[a].min(x);
                    hi[a] = hi[a].max(x);
                    c[a] += x;
                }
                count += 1.0;
            }
        }
        if count == 0.0 {
            return None;
        }
        c.iter_mut().for_each(|x| *x /= count);
        let size = (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt();
        let size = if size > 0.0 && size.is_finite() { size } else { 1.0 };
        Some(Self {
            model,
            centroid: c,
            size,
        })
    }

    /// The motion of global coordinate `coord` per unit of each of the six motions (of its
    /// local component where the nodal vector has a frame).
    fn row(&self, coord: usize) -> [f64; 6] {
        let (k, a) = (coord / 3, coord % 3);
        if let Some(frame) = self.model.vector_frame(k) {
            let axis = frame.axes()[a];
            let mut row = [0.0; 6];
            for b in 0..3 {
                let global = self.global_row(3 * k + b);
                for (r, g) in row.iter_mut().zip(global) {
                    *r += axis[b] * g;
                }
            }
            return row;
        }
        self.global_row(coord)
    }

    /// The motion of global component `coord % 3` of nodal vector `coord / 3`.
    fn global_row(&self, coord: usize) -> [f64; 6] {
        let (k, a) = (coord / 3, coord % 3);
        let q0 = self.model.reference_coordinates();
        let position = self.model.nodal_vectors()[k].functional == (0, 0, 0);
        let c = if position { self.centroid } else { [0.0; 3] };
        let g = [0, 1, 2].map(|d| q0[3 * k + d] - c[d]);
        let mut row = [0.0; 6];
        if position {
            row[a] = 1.0;
        }
        for b in 0..3 {
            // (e_b × g)_a
            let (b1, b2) = ((b + 1) % 3, (b + 2) % 3);
            let cross = if a == b1 {
                -g[b2]
            } else if a == b2 {
                g[b1]
            } else {
                0.0
            };
            row[3 + b] = cross / self.size;
        }
        row
    }

    /// The Gram matrix `AᵀA` of the motions' values at the coordinates `coords`.
    fn gram(&self, coords: impl Iterator<Item = usize>) -> [[f64; 6]; 6] {
        let mut gram = [[0.0f64; 6]; 6];
        for coord in coords {
            let row = self.row(coord);
            for i in 0..6 {
                for j in 0..6 {
                    gram[i][j] += row[i] * row[j];
                }
            }
        }
        gram
    }

    /// A basis of the null space of `gram` by Gauss–Jordan elimination with partial
    /// pivoting, one vector per free motion (its own coefficient 1).
    fn null_space(gram: [[f64; 6]; 6]) -> Vec<(usize, [f64; 6])> {
        let scale = (0..6).map(|i| gram[i][i]).fold(0.0f64, f64::max);
        let tol = 1e-10 * scale.max(f64::MIN_POSITIVE);
        let mut m = gram;
        let mut pivot_cols = Vec::new();
        let mut row = 0;
        for col in 0..6 {
            let Some(p) = (row..6).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs())) else {
                break;
            };
            if m[p][col].abs() <= tol {
                continue;
            }
            m.swap(row, p);
            let d = m[row][col];
            m[row].iter_mut().for_each(|x| *x /= d);
            let pivot_row = m[row];
            for (i, r) in m.iter_mut().enumerate() {
                if i != row {
                    let f = r[col];
                    for (x, p) in r.iter_mut().zip(&pivot_row) {
                        *x -= f * p;
                    }
                }
            }
            pivot_cols.push((row, col));
            row += 1;
        }
        (0..6)
            .filter(|free| !pivot_cols.iter().any(|(_, c)| c == free))
            .map(|free| {
                let mut a = [0.0; 6];
                a[free] = 1.0;
                for &(r, c) in &pivot_cols {
                    a[c] = -m[r][free];
                }
                (free, a)
            })
            .collect()
    }

    /// The free coordinate the motion `a` moves most: positions first (slopes are in other
    /// units), the first one on ties.
    fn most_moved(&self, a: &[f64; 6]) -> usize {
        let model = self.model;
        let scale = a.iter().fold(0.0f64, |x, y| x.max(y.abs()));
        let mut best: Option<(bool, f64, usize)> = None;
        for (k, v) in model.nodal_vectors().iter().enumerate() {
            let position = v.functional == (0, 0, 0);
            for coord in (3 * k..3 * k + 3).filter(|&c| !model.is_fixed(c)) {
                let row = self.row(coord);
                let m = (0..6).map(|j| row[j] * a[j]).sum::<f64>().abs();
                let better = match best {
                    None => m > 1e-9 * scale,
                    Some((p, bm, _)) => {
                        (position && !p && m > 1e-6 * scale) || (position == p && m > bm * (1.0 + 1e-9))
                    }
                };
                if better {
                    best = Some((position, m, coord));
                }
            }
        }
        best.map_or(0, |b| b.2)
    }

    fn fixed(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.model.n_coordinates()).filter(|&c| self.model.is_fixed(c))
    }
}

/// The rigid-body motions (translations, infinitesimal rotations about the centroid, and
/// their combinations) that leave every fixed or prescribed coordinate unchanged: the null
/// space of the motions' values at the fixed coordinates, each described in words and by
/// the free coordinate (node, nodal vector, component) it moves most.
pub fn free_rigid_modes(model: &Model) -> Vec<FreeRigidMode> {
    let Some(motions) = RigidMotions::new(model) else {
        return Vec::new();
    };
    RigidMotions::null_space(motions.gram(motions.fixed()))
        .into_iter()
        .map(|(free, a)| {
            let max = a.iter().fold(0.0f64, |x, y| x.max(y.abs()));
            let others: Vec<&str> = (0..6)
                .filter(|&j| j != free && a[j].abs() > 1e-6 * max)
                .map(|j| MOTION_NAMES[j])
                .collect();
            let motion = if others.is_empty() {
                MOTION_NAMES[free].to_string()
            } else {
                format!("{} combined with {}", MOTION_NAMES[free], others.join(", "))
            };
            FreeRigidMode {
                motion,
                coordinate: motions.most_moved(&a),
            }
        })
        .collect()
}

/// Free coordinates whose fixing removes every rigid-body mode, chosen greedily: the
/// coordinate the first remaining mode moves most, then the modes left with it fixed, and
/// so on (at most six).
pub fn missing_supports(model: &Model) -> Vec<usize> {
    let Some(motions) = RigidMotions::new(model) else {
        return Vec::new();
    };
    let mut chosen: Vec<usize> = Vec::new();
    while let Some((_, a)) =
        RigidMotions::null_space(motions.gram(motions.fixed().chain(chosen.iter().copied()))).first()
    {
        let coord = motions.most_moved(a);
        if chosen.contains(&coord) || chosen.len() >= 6 {
            break;
        }
        chosen.push(coord);
    }
    chosen
}

/// Cheap checks after building and before solving: something to solve, and some load.
pub fn preflight(built: &BuiltScene) -> Result<(), String> {
    let model = &built.model;
    if model.n_unknowns() == 0 {
        return Err(format!(
            "nothing to solve: the supports fix every one of the model's {} coordinates (0 unknowns); \
             remove or narrow a [[support]]",
            model.n_coordinates()
        ));
    }
    let free = free_rigid_modes(model);
    if !free.is_empty() {
        let modes: Vec<String> = free
            .iter()
            .map(|m| format!("{} (moves {})", m.motion, coordinate_name(model, m.coordinate)))
            .collect();
        let fixes: Vec<String> = missing_supports(model)
            .into_iter()
            .map(|c| coordinate_name(model, c))
            .collect();
        return Err(format!(
            "the model can move as a rigid body — {} — because the supports fix no coordinate \
             these motions move; likely missing: supports fixing {} (a translation needs r fixed \
             in its direction at one node, a rotation a second supported node)",
            modes.join("; "),
            fixes.join("; ")
        ));
    }
    // Scenes have no prescribed displacements or dead loads: the load is all there is.
    if model.load_norm().is_nan() || model.load_norm() <= 0.0 {
        return Err(
            "no load: every [[load]] is zero (or there is none), so the solution is the reference \
             state; add a [[load]] with a non-zero force"
                .into(),
        );
    }
    Ok(())
}

/// Peak resident set size from `/proc/self/status`.
pub fn peak_memory_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Solve a built scene; returns the result and the final global coordinates.
pub fn solve(
    file: &SceneFile,
    built: &BuiltScene,
    build_seconds: f64,
    observer: Option<&mut dyn FnMut(&Progress)>,
) -> (RunResult, Vec<f64>) {
    solve_cancellable(file, built, build_seconds, observer, None)
}

/// [`solve`] with a cancellation flag (set by a SIGINT handler): the solve then ends with
/// status `interrupted` and the last converged state.
pub fn solve_cancellable(
    file: &SceneFile,
    built: &BuiltScene,
    build_seconds: f64,
    observer: Option<&mut dyn FnMut(&Progress)>,
    cancel: Option<&AtomicBool>,
) -> (RunResult, Vec<f64>) {
    let model = &built.model;
    let t = Instant::now();
    let mut linear = None;
    let outcome = match preflight(built) {
        Err(m) => Err(m),
        Ok(()) if file.scene.analysis.kind.get_ref() == "linear" => {
            let solved = solve_linear(model, &file.scene.analysis.newton.linear);
            Ok(linear_outcome(solved, model, &mut linear))
        }
        Ok(()) => {
            let control = SolveControl { observer, cancel };
            Ok(solve_static_controlled(
                model,
                &file.scene.analysis.newton,
                control,
            ))
        }
    };
    let solve_seconds = t.elapsed().as_secs_f64();
    let mut status = RunStatus::Converged;
    let (u, lambda, report, error) = match outcome {
        Err(m) => {
            status = RunStatus::Failed;
            (model.initial_unknowns(), 0.0, SolveReport::default(), Some(m))
        }
        Ok(Ok(s)) => (s.unknowns, 1.0, s.report, None),
        Ok(Err(e)) => {
            status = if e.kind == SolveErrorKind::Interrupted {
                RunStatus::Interrupted
            } else {
                RunStatus::Failed
            };
            let msg = format!("{e}{}", name_unknowns(model, &e.unknowns));
            (
                e.last_converged_unknowns,
                e.last_converged_load_factor,
                e.report,
                Some(msg),
            )
        }
    };
    let warnings = report
        .warnings
        .iter()
        .map(|w| RunWarning {
            kind: serde_json::to_value(w.kind)
                .ok()
                .and_then(|v| v.as_str().map(str::to_string))
                .unwrap_or_default(),
            message: format!("{}{}", w.message, name_unknowns(model, &w.unknowns)),
        })
        .collect();
    let q = model.coordinates(&u);
    let q0 = model.reference_coordinates();
    let mut points = BTreeMap::new();
    for name in &file.scene.output.points {
        let node = built.mesh.points[name.get_ref()];
        // Every mesh node carries a position vector (all elements interpolate `r`), and
        // `SceneFile::build` has checked the names.
        let (Some(r), Some(r0)) = (model.node_position(&q, node), model.node_position(q0, node)) else {
            continue;
        };
        points.insert(
            name.get_ref().clone(),
            PointResult {
                node,
                reference: [r0.x, r0.y, r0.z],
                displacement: [r.x - r0.x, r.y - r0.y, r.z - r0.z],
            },
        );
    }
    let mut reaction = [0.0; 3];
    let mut external_work = 0.0;
    // A linear analysis reports the reactions and the energy of its own (linearized)
    // equations: the nonlinear residual of a linear state is its small-deflection error and
    // its reactions would not balance the loads.
    let is_linear = file.scene.analysis.kind.get_ref() == "linear";
    let residual = if is_linear {
        model.linearized_residual(&q, lambda)
    } else {
        model.global_residual(&q, lambda)
    };
    if let Ok(res) = residual {
        for (k, v) in model.nodal_vectors().iter().enumerate() {
            if v.functional() == Functional::new(0, 0, 0) {
                // Equilibrium Q_int = F_ext + R: the support exerts R = Q_int − F_ext along
                // the directions it fixes.
                let g = Vector3::new(res[3 * k], res[3 * k + 1], res[3 * k + 2]);
                let held = model.fixed_part(k, g);
                for (a, r) in reaction.iter_mut().enumerate() {
                    *r += held[a];
                }
            }
        }
        for (c, f) in model.external_load().iter().enumerate() {
            external_work += lambda * f * (q[c] - q0[c]);
        }
    }
    let elastic_energy = if is_linear {
        model.linearized_energy(&q)
    } else {
        model.energy_of(&q)
    }
    .unwrap_or(f64::NAN);
    let seconds = report.seconds;
    let result = RunResult {
        status,
        analysis: file.scene.analysis.kind.get_ref().clone(),
        program_version: PROGRAM_VERSION.to_string(),
        scene_hash: text_hash(&file.source),
        units: UNITS_NOTE.to_string(),
        scene: file.path.display().to_string(),
        title: file.scene.title.clone(),
        variant: built.variant.name().to_string(),
        elements: model.n_elements(),
        nodes: model.n_nodes(),
        unknowns: model.n_unknowns(),
        converged: status == RunStatus::Converged,
        load_factor: lambda,
        last_converged_load_factor: lambda,
        error,
        warnings,
        points,
        reaction_force: reaction,
        elastic_energy,
        external_work,
        newton_iterations: report.total_iterations,
        load_steps: report.converged_steps,
        newton: report,
        linear,
        timings: RunTimings {
            build: build_seconds,
            solve: solve_seconds,
            element_evaluation: seconds.element,
            assembly_scatter: seconds.scatter,
            factorization_and_solve: seconds.linear,
            output: 0.0,
        },
        peak_memory_bytes: peak_memory_bytes(),
        stress: None,
    };
    (result, q)
}

/// A linear analysis's result in the form of a static solve's: one factorization, no
/// iterations or load steps (`report` totals stay zero), its own report in `linear`.
#[allow(clippy::result_large_err)]
fn linear_outcome(
    solved: Result<ancf_solvers::LinearStaticSolution, LinearStaticError>,
    model: &Model,
    linear: &mut Option<LinearStaticReport>,
) -> Result<StaticSolution, SolveError> {
    match solved {
        Ok(s) => {
            let report = SolveReport {
                seconds: s.report.seconds,
                linear: s.report.linear.clone(),
                warnings: s.report.warnings.clone(),
                ..SolveReport::default()
            };
            let solution = StaticSolution {
                unknowns: s.unknowns,
                load_factor: 1.0,
                residual_norm: s.report.nonlinear_residual_norm,
                report,
            };
            *linear = Some(s.report);
            Ok(solution)
        }
        Err(e) => {
            let unknowns = match &e {
                LinearStaticError::Linear(LinearSolverError::SingularTangent {
                    unknown: Some(i), ..
                }) => vec![*i],
                _ => Vec::new(),
            };
            Err(SolveError {
                kind: SolveErrorKind::LinearSolver(e.to_string()),
                last_converged_load_factor: 0.0,
                last_converged_unknowns: model.initial_unknowns(),
                report: SolveReport::default(),
                unknowns,
            })
        }
    }
}

/// The deformed shape resampled on `m × m` cells per element.
pub fn deformed_grid(built: &BuiltScene, q: &[f64], m: usize) -> VtuGrid {
    let model = &built.model;
    let q0 = model.reference_coordinates();
    let mut grid = VtuGrid::with_fields(&["displacement"], &["w"], &["element"]);
    for e in 0..model.n_elements() {
        let el = model.element(e);
        let qe = model.element_coordinates(e, q);
        let q0e = model.element_coordinates(e, q0);
        let mut pts = Vec::with_capacity((m + 1) * (m + 1));
        let mut disp = Vec::with_capacity((m + 1) * (m + 1));
        let mut w = Vec::with_capacity((m + 1) * (m + 1));
        for j in 0..=m {
            for i in 0..=m {
                let xi = [
                    -1.0 + 2.0 * i as f64 / m as f64,
                    -1.0 + 2.0 * j as f64 / m as f64,
                    0.0,
                ];
                let r = el.position(&qe, xi);
                let r0 = el.position(&q0e, xi);
                pts.push([r.x, r.y, r.z]);
                disp.push([r.x - r0.x, r.y - r0.y, r.z - r0.z]);
                w.push(r.z - r0.z);
            }
        }
        grid.append_patch(m, &pts, &[&disp], &[&w], &[e as f64]);
    }
    grid
}

/// Refuse to write into a directory that already holds files, unless forced.
pub fn prepare_output_dir(dir: &Path, force: bool, files: &[&str]) -> Result<(), String> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(format!("{} exists and is not a directory", dir.display()));
        }
        let clashes: Vec<String> = files
            .iter()
            .filter(|f| dir.join(f).exists())
            .map(|f| dir.join(f).display().to_string())
            .collect();
        if !clashes.is_empty() && !force {
            return Err(format!(
                "refusing to overwrite existing output ({}); pass --force to overwrite, or choose another --out",
                clashes.join(", ")
            ));
        }
    } else {
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    Ok(())
}

/// Default output directory of a scene: `out/<scene stem>`.
pub fn default_out_dir(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "scene".into());
    PathBuf::from("out").join(stem)
}
