//! `ancf run`: solve a scene and write `result.json` and a `.vtu` of the deformed shape.

use crate::output::vtu::VtuGrid;
use crate::scene::{BuiltScene, SceneFile};
use ancf_core::interpolation::Functional;
use ancf_core::system::StaticSystem;
use ancf_solvers::{solve_static, Progress, SolveReport};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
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

/// The content of `result.json`.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    pub scene: String,
    pub title: Option<String>,
    pub variant: String,
    pub elements: usize,
    pub nodes: usize,
    pub unknowns: usize,
    pub converged: bool,
    /// Load factor reached (1 when converged).
    pub load_factor: f64,
    pub error: Option<String>,
    pub points: BTreeMap<String, PointResult>,
    /// Total support reaction force on the positions (sum over fixed position coordinates).
    pub reaction_force: [f64; 3],
    pub elastic_energy: f64,
    pub external_work: f64,
    pub newton_iterations: usize,
    pub load_steps: usize,
    pub newton: SolveReport,
    pub timings: RunTimings,
    /// Peak resident memory of the process [bytes] (Linux `VmHWM`), if available.
    pub peak_memory_bytes: Option<u64>,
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
                "  {name}: displacement = [{:.6e}, {:.6e}, {:.6e}] m\n",
                p.displacement[0], p.displacement[1], p.displacement[2]
            );
        }
        s += &format!(
            "  {} in {} Newton iterations over {} load step(s), {:.3} s (solve {:.3} s)\n",
            if self.converged {
                "converged"
            } else {
                "NOT converged"
            },
            self.newton_iterations,
            self.load_steps,
            self.timings.build + self.timings.solve + self.timings.output,
            self.timings.solve
        );
        if let Some(e) = &self.error {
            s += &format!("  error: {e}\n");
        }
        s
    }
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
    let model = &built.model;
    let t = Instant::now();
    let outcome = solve_static(model, &file.scene.analysis.newton, observer);
    let solve_seconds = t.elapsed().as_secs_f64();
    let (u, lambda, report, error) = match outcome {
        Ok(s) => (s.unknowns, 1.0, s.report, None),
        Err(e) => (
            e.last_converged_unknowns.clone(),
            e.last_converged_load_factor,
            e.report.clone(),
            Some(e.to_string()),
        ),
    };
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
    if let Ok(res) = model.global_residual(&q, lambda) {
        for (k, v) in model.nodal_vectors().iter().enumerate() {
            if v.functional() == Functional::new(0, 0, 0) {
                for (a, r) in reaction.iter_mut().enumerate() {
                    if model.is_fixed(3 * k + a) {
                        // Equilibrium Q_int = F_ext + R: the support exerts R = Q_int − F_ext.
                        *r += res[3 * k + a];
                    }
                }
            }
        }
        for (c, f) in model.external_load().iter().enumerate() {
            external_work += lambda * f * (q[c] - q0[c]);
        }
    }
    let elastic_energy = model.energy_of(&q).unwrap_or(f64::NAN);
    let seconds = report.seconds;
    let result = RunResult {
        scene: file.path.display().to_string(),
        title: file.scene.title.clone(),
        variant: built.variant.name().to_string(),
        elements: model.n_elements(),
        nodes: model.n_nodes(),
        unknowns: model.n_unknowns(),
        converged: error.is_none(),
        load_factor: lambda,
        error,
        points,
        reaction_force: reaction,
        elastic_energy,
        external_work,
        newton_iterations: report.total_iterations,
        load_steps: report.converged_steps,
        newton: report,
        timings: RunTimings {
            build: build_seconds,
            solve: solve_seconds,
            element_evaluation: seconds.element,
            assembly_scatter: seconds.scatter,
            factorization_and_solve: seconds.linear,
            output: 0.0,
        },
        peak_memory_bytes: peak_memory_bytes(),
    };
    (result, q)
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
