//! `ancf run` for `analysis.kind = "ale"`: the ALE-ANCF plate with moving nodes (thesis
//! Section 7, `ancf_elements::ale`), integrated by `ancf_solvers::lagrangian` from the
//! static equilibrium at `t = 0`, with the motions of the node columns and rows prescribed
//! by constraints (eq. 7.37). Writes `result.json`, `path.csv` (per step: time, material
//! coordinates and displacement of the tracked node, energies, constraint violation), and,
//! with `compare_at`, the static solutions of the conventional element with the nodes
//! placed where the moving ones are (`comparison.csv`, and `displacement.svg` /
//! `energy.svg` plotting both curves, thesis Fig. 7–8).

use crate::output::plot::{line_plot_svg, PlotSpec, Series};
use crate::run::{text_hash, RunStatus, PROGRAM_VERSION};
use crate::scene::{BuiltScene, SceneFile};
use ancf_core::constraint::{Constraint, TimeFunction};
use ancf_core::interpolation::{Functional, Interpolation};
use ancf_core::lagrangian::{LagrangianSystem, PrescribedCoordinate};
use ancf_elements::ale::{AlePlate, AleSystem};
use ancf_elements::{Thin36C0, Thin36C1, Thin48C1};
use ancf_solvers::lagrangian::{integrate, solve_static, ConstantMass, LagrangianOptions};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// `[analysis.ale]`: the moving-node analysis.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct AleSpec {
    /// Material coordinates of the node columns at `t = 0` [m], from 0 to `geometry.lx`
    /// (`mesh.nx + 1` increasing values; thesis eq. 7.24).
    pub columns: Vec<f64>,
    /// Material coordinates of the node rows at `t = 0` [m], from 0 to `geometry.ly`.
    pub rows: Vec<f64>,
    /// Motions of interior columns and rows, `{ column = i, speed = v }` or
    /// `{ row = j, speed = v }`: the material coordinate is its initial value plus `v t`
    /// (thesis eq. 7.37). Interior columns and rows without a motion stay where they are.
    #[serde(default)]
    pub motion: Vec<MotionSpec>,
    /// The integrator (`time_step`, `end_time`, `spectral_radius`, `max_iterations`,
    /// `residual_tolerance`, `constraint_tolerance`; see
    /// `ancf_solvers::lagrangian::LagrangianOptions`).
    pub integrator: LagrangianOptions,
    /// Times [s] at which the state is compared with the static solution of the
    /// conventional element with the nodes placed where the moving ones are (default none).
    #[serde(default)]
    pub compare_at: Vec<f64>,
    /// The named point whose node is tracked in `path.csv` and the comparison (default
    /// `center`).
    #[serde(default)]
    pub track: Option<String>,
}

/// The prescribed motion of one node column or row.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    /// The interior column `1 … n_x − 1`.
    #[serde(default)]
    pub column: Option<usize>,
    /// The interior row `1 … n_y − 1`.
    #[serde(default)]
    pub row: Option<usize>,
    /// Speed [m/s] in the material.
    pub speed: f64,
}

impl AleSpec {
    /// Checks the values against the mesh; the message names the field.
    pub fn validate(&self, nx: usize, ny: usize, lx: f64, ly: f64) -> Result<(), String> {
        for (label, x, n, length) in [("columns", &self.columns, nx, lx), ("rows", &self.rows, ny, ly)] {
            if x.len() != n + 1 {
                return Err(format!(
                    "analysis.ale.{label}: {} values for a mesh of {n} elements (need {})",
                    x.len(),
                    n + 1
                ));
            }
            if x[0].abs() > 1e-12 * length || (x[n] - length).abs() > 1e-12 * length {
                return Err(format!(
                    "analysis.ale.{label} must run from 0 to {length} (the plate), got {} … {}",
                    x[0], x[n]
                ));
            }
            if x.windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            {
                return Err(format!("analysis.ale.{label} must increase"));
            }
        }
        for (k, m) in self.motion.iter().enumerate() {
            let ok = match (m.column, m.row) {
                (Some(i), None) => i >= 1 && i < nx,
                (None, Some(j)) => j >= 1 && j < ny,
                _ => false,
            };
            if !ok {
                return Err(format!(
                    "analysis.ale.motion[{k}]: give one interior `column` (1 … {}) or `row` (1 … {})",
                    nx.saturating_sub(1),
                    ny.saturating_sub(1)
                ));
            }
            if !m.speed.is_finite() {
                return Err(format!("analysis.ale.motion[{k}].speed is not finite"));
            }
        }
        self.integrator
            .validate()
            .map_err(|m| format!("analysis.ale.integrator: {m}"))?;
        if let Some(t) = self
            .compare_at
            .iter()
            .find(|t| !(t.is_finite() && **t >= 0.0 && **t <= self.integrator.end_time))
        {
            return Err(format!(
                "analysis.ale.compare_at: {t} s is outside the integration (0 … end_time)"
            ));
        }
        // The material coordinates must keep their order over the whole run.
        let end = self.integrator.end_time;
        for (label, x, is_col) in [("columns", &self.columns, true), ("rows", &self.rows, false)] {
            let at_end: Vec<f64> = (0..x.len()).map(|k| x[k] + self.speed(is_col, k) * end).collect();
            if at_end.windows(2).any(|w| w[1] <= w[0]) {
                return Err(format!(
                    "analysis.ale: the moving {label} cross or meet by end_time = {end} s (at {at_end:?}): an element would vanish"
                ));
            }
        }
        Ok(())
    }

    fn speed(&self, column: bool, k: usize) -> f64 {
        self.motion
            .iter()
            .filter(|m| {
                if column {
                    m.column == Some(k)
                } else {
                    m.row == Some(k)
                }
            })
            .map(|m| m.speed)
            .sum()
    }

    /// The material coordinates at time `t`.
    pub fn at(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let cols = (0..self.columns.len())
            .map(|k| self.columns[k] + self.speed(true, k) * t)
            .collect();
        let rows = (0..self.rows.len())
            .map(|k| self.rows[k] + self.speed(false, k) * t)
            .collect();
        (cols, rows)
    }
}

/// One comparison with the conventional static solution.
#[derive(Clone, Debug, Serialize)]
pub struct AleComparison {
    /// Time (s).
    pub time: f64,
    /// Material coordinates `(n, m)` of the tracked node (m).
    pub node_position: [f64; 2],
    /// Transverse displacement of the tracked node, ALE run (m).
    pub displacement: f64,
    /// The same from the static solution of the conventional model (m).
    pub static_displacement: f64,
    /// Relative difference.
    pub displacement_error: f64,
    /// Elastic energy, ALE run (J).
    pub energy: f64,
    /// Elastic energy of the static solution (J).
    pub static_energy: f64,
    /// Relative difference.
    pub energy_error: f64,
}

/// `result.json` of an ALE run.
#[derive(Clone, Debug, Serialize)]
pub struct AleResult {
    /// `converged` (reached the end time with every step within its tolerances) or `failed`.
    pub status: RunStatus,
    /// Always `ale`.
    pub analysis: String,
    /// Version of the program that wrote this file.
    pub program_version: String,
    /// `fnv1a64:` hash of the scene file's text.
    pub scene_hash: String,
    /// The scene file.
    pub scene: String,
    /// The scene's title.
    pub title: Option<String>,
    /// The element variant.
    pub variant: String,
    /// Unknowns (ANCF coordinates and interior material coordinates).
    pub unknowns: usize,
    /// The integrator settings.
    pub options: LagrangianOptions,
    /// Steps completed.
    pub steps: usize,
    /// Newton iterations, all steps (and the static solve).
    pub iterations: usize,
    /// Steps accepted at the residual's round-off floor above `residual_tolerance`.
    pub round_off_limited_steps: usize,
    /// The largest `‖Φ‖∞` over all states.
    pub max_constraint_violation: f64,
    /// Wall time (s).
    pub seconds: f64,
    /// Wall time per step (s).
    pub seconds_per_step: f64,
    /// The tracked node.
    pub tracked_node: usize,
    /// The comparisons of `compare_at`.
    pub comparisons: Vec<AleComparison>,
    /// The largest relative difference of the tracked displacement over the comparisons.
    pub max_displacement_error: f64,
    /// The largest relative difference of the elastic energy over the comparisons.
    pub max_energy_error: f64,
    /// The failure, if any.
    pub error: Option<String>,
}

impl AleResult {
    /// A few lines for the terminal.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "ale: {} steps, {} Newton iterations, {:.2} s ({:.2e} s per step), max |Φ| {:.1e}, {} steps at the round-off floor\n",
            self.steps,
            self.iterations,
            self.seconds,
            self.seconds_per_step,
            self.max_constraint_violation,
            self.round_off_limited_steps
        );
        for c in &self.comparisons {
            let _ = writeln!(
                s,
                "  t = {:6.2} s, node at ({:.4}, {:.4}): w = {:.6e} m (static {:.6e}, {:+.3} %), U = {:.6e} J (static {:.6e}, {:+.3} %)",
                c.time,
                c.node_position[0],
                c.node_position[1],
                c.displacement,
                c.static_displacement,
                100.0 * c.displacement_error,
                c.energy,
                c.static_energy,
                100.0 * c.energy_error
            );
        }
        s
    }
}

/// The thin plate variants an ALE analysis runs with.
pub const VARIANTS: [&str; 3] = ["thin36-c1", "thin36-c0", "thin48-c1"];

/// The files an ALE run writes.
pub const OUTPUT_FILES: [&str; 6] = [
    "result.json",
    "path.csv",
    "comparison.csv",
    "displacement.svg",
    "energy.svg",
    "report.md",
];

/// Run the ALE analysis of a validated scene (see the module docs); `log` prints a line
/// per tenth of the run to stderr.
pub fn run_ale(file: &SceneFile, built: &BuiltScene, out: &Path, log: bool) -> AleResult {
    let interpolation = built.variant.name();
    match interpolation {
        "thin36-c1" => run_with::<Thin36C1>(file, built, out, log),
        "thin36-c0" => run_with::<Thin36C0>(file, built, out, log),
        "thin48-c1" => run_with::<Thin48C1>(file, built, out, log),
        other => failed(file, built, format!("analysis.kind = \"ale\" needs a thin plate variant (thin36-c1, thin36-c0, thin48-c1), got {other}")),
    }
}

fn failed(file: &SceneFile, built: &BuiltScene, error: String) -> AleResult {
    AleResult {
        status: RunStatus::Failed,
        analysis: "ale".into(),
        program_version: PROGRAM_VERSION.into(),
        scene_hash: text_hash(&file.source),
        scene: file.path.display().to_string(),
        title: file.scene.title.clone(),
        variant: built.variant.name().into(),
        unknowns: 0,
        options: file
            .scene
            .analysis
            .ale
            .as_ref()
            .map(|a| a.integrator.clone())
            .unwrap_or_default(),
        steps: 0,
        iterations: 0,
        round_off_limited_steps: 0,
        max_constraint_violation: 0.0,
        seconds: 0.0,
        seconds_per_step: 0.0,
        tracked_node: 0,
        comparisons: Vec::new(),
        max_displacement_error: 0.0,
        max_energy_error: 0.0,
        error: Some(error),
    }
}

/// The ALE system of the scene: its mesh, material, supports (fixed nodal components of the
/// uniform mesh's nodes, carried by the same nodes wherever they move) and point forces.
fn ale_system<I: Interpolation>(
    file: &SceneFile,
    built: &BuiltScene,
    spec: &AleSpec,
) -> Result<AleSystem<I>, String> {
    let model = &built.model;
    let (nx, ny) = (spec.columns.len() - 1, spec.rows.len() - 1);
    let material = file.material().map_err(|e| e.to_string())?;
    let plate = AlePlate::<I>::new(nx, ny, built.thickness, material, 3)?;
    let mut system = AleSystem::new(plate, &spec.columns, &spec.rows)?;
    let functionals: Vec<Functional> = I::DOFS[..I::N_SHAPE / 4].iter().map(|d| d.functional).collect();
    let load = model.external_load();
    for node in 0..model.n_nodes() {
        for (f, functional) in functionals.iter().enumerate() {
            let Some(v) = model.vector_index(node, *functional) else {
                continue;
            };
            for k in 0..3 {
                if model.is_fixed(3 * v + k) {
                    system.fix(node, f, k)?;
                }
                if load[3 * v + k] != 0.0 && f != 0 {
                    return Err("analysis.kind = \"ale\": loads on slopes are not supported".into());
                }
            }
            if f == 0 {
                system.add_nodal_force(node, [load[3 * v], load[3 * v + 1], load[3 * v + 2]])?;
            }
        }
    }
    Ok(system)
}

fn run_with<I: Interpolation>(file: &SceneFile, built: &BuiltScene, out: &Path, log: bool) -> AleResult {
    let clock = Instant::now();
    let Some(spec) = file.scene.analysis.ale.clone() else {
        return failed(file, built, "analysis.kind = \"ale\" needs [analysis.ale]".into());
    };
    let mut result = failed(file, built, String::new());
    result.error = None;
    let tracked = spec.track.clone().unwrap_or_else(|| "center".into());
    let Some(&node) = built.points().get(&tracked) else {
        return failed(
            file,
            built,
            format!("analysis.ale.track = \"{tracked}\": no such point"),
        );
    };
    result.tracked_node = node;
    let outcome = (|| -> Result<(), String> {
        let system = ale_system::<I>(file, built, &spec)?;
        result.unknowns = system.n_unknowns();
        let plate = system.plate();
        let q0 = system.coordinates(&system.initial_unknowns());
        let (nx, ny) = plate.mesh();
        let mut constraints: Vec<Box<dyn Constraint>> = Vec::new();
        for (label, count, is_col) in [("column", nx, true), ("row", ny, false)] {
            for k in 1..count {
                let g = if is_col {
                    plate.column_coordinate(k)
                } else {
                    plate.row_coordinate(k)
                };
                let speed = spec.speed(is_col, k);
                let motion: TimeFunction = Arc::new(move |t| speed * t);
                let unknown = system
                    .unknown_of(g)
                    .ok_or("interior material coordinates are unknowns")?;
                constraints.push(Box::new(PrescribedCoordinate::new(
                    format!("material {label} {k}"),
                    unknown,
                    q0[g],
                    motion,
                )));
            }
        }
        let options = &spec.integrator;
        let equilibrium = solve_static(&system, &constraints, 0.0, options).map_err(|e| e.to_string())?;
        result.iterations += equilibrium.iterations;
        let column_of = node % (nx + 1);
        let row_of = node / (nx + 1);
        let w_coordinate = plate.vector_coordinate(node, 0, 2);
        let mut csv = String::from(
            "time_s,node_n_m,node_m_m,ux_m,uy_m,uz_m,kinetic_J,strain_J,constraint_violation,iterations\n",
        );
        let mut path: Vec<(f64, f64, f64)> = Vec::new();
        let mut states: Vec<(f64, Vec<f64>, f64)> = Vec::new();
        let steps_total = (options.end_time / options.time_step).ceil() as usize;
        let n = system.n_unknowns();
        let mut count = 0usize;
        integrate(
            &system,
            &constraints,
            equilibrium.position.clone(),
            vec![0.0; n],
            options,
            |s| {
                let q = system.coordinates(&s.position);
                let material_n = q[plate.column_coordinate(column_of)];
                let material_m = q[plate.row_coordinate(row_of)];
                let u: [f64; 3] = std::array::from_fn(|k| {
                    q[plate.vector_coordinate(node, 0, k)]
                        - if k == 0 {
                            material_n
                        } else if k == 1 {
                            material_m
                        } else {
                            0.0
                        }
                });
                let _ = writeln!(
                    csv,
                    "{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{}",
                    s.time,
                    material_n,
                    material_m,
                    u[0],
                    u[1],
                    u[2],
                    s.kinetic,
                    s.strain,
                    s.constraint_violation,
                    s.iterations
                );
                path.push((s.time, q[w_coordinate], s.strain));
                result.max_constraint_violation = result.max_constraint_violation.max(s.constraint_violation);
                result.round_off_limited_steps += usize::from(s.round_off_limited);
                if s.time > 0.0 {
                    result.steps += 1;
                    result.iterations += s.iterations;
                }
                if spec
                    .compare_at
                    .iter()
                    .any(|t| (t - s.time).abs() <= 1e-9 * options.end_time.max(1.0))
                {
                    states.push((s.time, q.clone(), s.strain));
                }
                count += 1;
                if log && steps_total >= 10 && count.is_multiple_of((steps_total / 10).max(1)) {
                    eprintln!(
                        "  t = {:.3} s: w = {:.6e} m, U = {:.6e} J, {} iterations",
                        s.time, q[w_coordinate], s.strain, s.iterations
                    );
                }
            },
        )
        .map_err(|e| e.to_string())?;
        crate::output::write_atomically(&out.join("path.csv"), |w| w.write_all(csv.as_bytes()))
            .map_err(|e| format!("writing path.csv: {e}"))?;
        // The conventional static solutions at the comparison times.
        let mut table = String::from(
            "time_s,node_n_m,node_m_m,w_ale_m,w_static_m,w_error,energy_ale_J,energy_static_J,energy_error\n",
        );
        for (time, q, strain) in &states {
            let (cols, rows) = spec.at(*time);
            let model = system.conventional_model(&cols, &rows)?;
            let conventional = ConstantMass::new(&model, plate.mass_density())?;
            let stat = solve_static(&conventional, &[], 0.0, options)
                .map_err(|e| format!("static comparison at t = {time} s: {e}"))?;
            let full = model.coordinates(&stat.position);
            let v = model
                .vector_index(node, Functional::new(0, 0, 0))
                .ok_or("tracked node has no position")?;
            let c = AleComparison {
                time: *time,
                node_position: [cols[column_of], rows[row_of]],
                displacement: q[w_coordinate],
                static_displacement: full[3 * v + 2],
                displacement_error: (q[w_coordinate] - full[3 * v + 2]) / full[3 * v + 2],
                energy: *strain,
                static_energy: stat.strain,
                energy_error: (strain - stat.strain) / stat.strain,
            };
            let _ = writeln!(
                table,
                "{},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
                c.time,
                c.node_position[0],
                c.node_position[1],
                c.displacement,
                c.static_displacement,
                c.displacement_error,
                c.energy,
                c.static_energy,
                c.energy_error
            );
            result.max_displacement_error = result.max_displacement_error.max(c.displacement_error.abs());
            result.max_energy_error = result.max_energy_error.max(c.energy_error.abs());
            result.comparisons.push(c);
        }
        crate::output::write_atomically(&out.join("comparison.csv"), |w| w.write_all(table.as_bytes()))
            .map_err(|e| format!("writing comparison.csv: {e}"))?;
        for (file_name, title, y_label, pick) in [
            (
                "displacement.svg",
                "Transverse displacement of the moving node",
                "w (m)",
                1usize,
            ),
            ("energy.svg", "Elastic energy", "U (J)", 2),
        ] {
            let value = |p: &(f64, f64, f64)| if pick == 1 { p.1 } else { p.2 };
            let series = vec![
                Series {
                    label: "ALE-ANCF, moving node".into(),
                    points: path.iter().map(|p| (p.0, value(p))).collect(),
                },
                Series {
                    label: format!(
                        "static, conventional {} with the node placed there",
                        built.variant.name()
                    ),
                    points: result
                        .comparisons
                        .iter()
                        .map(|c| {
                            (
                                c.time,
                                if pick == 1 {
                                    c.static_displacement
                                } else {
                                    c.static_energy
                                },
                            )
                        })
                        .collect(),
                },
            ];
            let spec = PlotSpec {
                title,
                x_label: "t (s)",
                y_label,
                log_x: false,
                log_y: false,
            };
            line_plot_svg(&out.join(file_name), &spec, &series)?;
        }
        Ok(())
    })();
    result.seconds = clock.elapsed().as_secs_f64();
    if outcome.is_ok() {
        let report = report(file, &result);
        if let Err(e) =
            crate::output::write_atomically(&out.join("report.md"), |w| w.write_all(report.as_bytes()))
        {
            result.error = Some(format!("writing report.md: {e}"));
        }
    }
    result.seconds_per_step = result.seconds / result.steps.max(1) as f64;
    match outcome {
        Ok(()) => result.status = RunStatus::Converged,
        Err(e) => {
            result.status = RunStatus::Failed;
            result.error = Some(e);
        }
    }
    result
}

/// `report.md`: the comparison table and the plots, generated from the run.
fn report(file: &SceneFile, r: &AleResult) -> String {
    let mut s = format!(
        "# {}\n\nGenerated by `ancf run {}` ({}; {} unknowns, {} steps of {} s, ρ∞ = {}, {} Newton iterations, \
         {:.1} s wall time on the machine that ran it, max |Φ| = {:.1e}, {} steps at the round-off floor).\n\n",
        r.title.as_deref().unwrap_or("ALE-ANCF run"),
        file.path.display(),
        r.variant,
        r.unknowns,
        r.steps,
        r.options.time_step,
        r.options.spectral_radius,
        r.iterations,
        r.seconds,
        r.max_constraint_violation,
        r.round_off_limited_steps
    );
    s.push_str(
        "The moving node against static solutions of the conventional element with the node placed where the \
         moving one is (thesis Section 7.3, Fig. 7–8):\n\n\
         | t (s) | node (n, m) (m) | w ALE (m) | w static (m) | difference | U ALE (J) | U static (J) | difference |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for c in &r.comparisons {
        let _ = writeln!(
            s,
            "| {} | ({:.3}, {:.3}) | {:.6e} | {:.6e} | {:+.3} % | {:.6e} | {:.6e} | {:+.3} % |",
            c.time,
            c.node_position[0],
            c.node_position[1],
            c.displacement,
            c.static_displacement,
            100.0 * c.displacement_error,
            c.energy,
            c.static_energy,
            100.0 * c.energy_error
        );
    }
    let _ = writeln!(
        s,
        "\nLargest differences: {:.3} % (displacement), {:.3} % (energy).\n\n![displacement](displacement.svg)\n\n![energy](energy.svg)",
        100.0 * r.max_displacement_error,
        100.0 * r.max_energy_error
    );
    s
}
