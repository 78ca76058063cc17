//! `ancf run` for `analysis.kind = "dynamic"`: implicit time integration
//! (`ancf_solvers::dynamics`, generalized-α) from the reference or a static equilibrium,
//! with an initial rigid velocity and spin; writes `result.json`, `energy.csv` (energies
//! and momenta per step) and a ParaView series (`dynamic.pvd` + `step-NNNNNN.vtu`).

use crate::output::vtu::{write_pvd, write_vtu};
use crate::run::{deformed_grid, peak_memory_bytes, text_hash, RunStatus, PROGRAM_VERSION};
use crate::scene::{BuiltScene, SceneFile};
use ancf_core::constraint::ConstraintSet;
use ancf_core::system::StaticSystem;
use ancf_solvers::dynamics::{integrate_constrained, DynamicsOptions, StepControl, StepEnergy};
use ancf_solvers::solve_static;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// `result.json` of a dynamic run.
#[derive(Clone, Debug, Serialize)]
pub struct TransientResult {
    /// `converged` (reached the end time), `failed` or `interrupted`.
    pub status: RunStatus,
    /// Always `dynamic`.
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
    /// Number of unknowns.
    pub unknowns: usize,
    /// The integrator settings used.
    pub options: DynamicsOptions,
    /// Steps completed.
    pub steps: usize,
    /// Time reached [s].
    pub time: f64,
    /// Newton iterations, all steps.
    pub newton_iterations: usize,
    /// Numeric factorizations (the mass matrix's, then the effective tangents').
    pub factorizations: usize,
    /// Newton corrections solved with the factorization of an earlier effective tangent
    /// (`factorization_reuse`).
    pub held_factorization_solves: usize,
    /// Steps accepted at the residual's round-off floor (see `ancf_solvers::dynamics`).
    pub round_off_limited_steps: usize,
    /// Steps rejected and repeated with a smaller step (`adaptive`; 0 with fixed steps).
    pub rejected_steps: usize,
    /// The smallest and largest accepted step [s].
    pub step_range: (f64, f64),
    /// Energies at the start.
    pub initial_energy: Option<StepEnergy>,
    /// Energies at the end.
    pub final_energy: Option<StepEnergy>,
    /// Largest `|total − total₀| / max(kinetic₀ + strain₀, …)` over the steps.
    pub energy_drift: f64,
    /// Wall time per step [s] and of the initial static solve [s].
    pub seconds_per_step: f64,
    /// The initial static solve [s] (0 without).
    pub static_seconds: f64,
    /// VTU files written.
    pub vtu_files: usize,
    /// The scene's `[[constraint]]`s (their names; empty without).
    pub constraints: Vec<String>,
    /// The largest constraint violation `‖Φ‖∞` over all states (0 without constraints).
    pub max_constraint_violation: f64,
    /// What failed, if anything.
    pub error: Option<String>,
    /// Peak resident memory of the process [bytes], if available.
    pub peak_memory_bytes: Option<u64>,
}

/// Initial unknowns and velocities of a dynamic scene.
fn initial_state(file: &SceneFile, built: &BuiltScene) -> Result<(Vec<f64>, Vec<f64>, f64), String> {
    let model = &built.model;
    let a = &file.scene.analysis;
    let t = Instant::now();
    let d0 = match a.initial_state.as_ref().map(|s| s.get_ref().as_str()) {
        Some("static") => {
            crate::run::preflight(built)?;
            solve_static(model, &a.newton, None)
                .map_err(|e| format!("the initial static solve failed: {e}"))?
                .unknowns
        }
        _ => model.initial_unknowns(),
    };
    let static_seconds = t.elapsed().as_secs_f64();
    let velocity = a.initial_velocity.unwrap_or([0.0; 3]);
    let spin = a.initial_spin.unwrap_or([0.0; 3]);
    let q = model.coordinates(&d0);
    // Centroid of the nodes' positions.
    let (mut c, mut count) = ([0.0f64; 3], 0.0f64);
    for (k, v) in model.nodal_vectors().iter().enumerate() {
        if v.functional == (0, 0, 0) {
            for a in 0..3 {
                c[a] += q[3 * k + a];
            }
            count += 1.0;
        }
    }
    c.iter_mut().for_each(|x| *x /= count.max(1.0));
    // A rigid velocity field: ṙ = v + ω × (r − c), slopes ω × g.
    let v0 = (0..model.n_unknowns())
        .map(|i| {
            let coord = model.coordinate_of_unknown(i).unwrap_or(0);
            let (k, comp) = (coord / 3, coord % 3);
            let position = model.nodal_vectors()[k].functional == (0, 0, 0);
            let g: [f64; 3] = std::array::from_fn(|b| q[3 * k + b] - if position { c[b] } else { 0.0 });
            let w = [
                spin[1] * g[2] - spin[2] * g[1],
                spin[2] * g[0] - spin[0] * g[2],
                spin[0] * g[1] - spin[1] * g[0],
            ];
            w[comp] + if position { velocity[comp] } else { 0.0 }
        })
        .collect();
    Ok((d0, v0, static_seconds))
}

/// Run a dynamic scene, writing into `out`. `cancel` stops after the current step.
pub fn run_transient(
    file: &SceneFile,
    built: &BuiltScene,
    out: &Path,
    log: bool,
    cancel: Option<&AtomicBool>,
) -> TransientResult {
    let model = &built.model;
    let a = &file.scene.analysis;
    let options = a.dynamic.clone().unwrap_or_default();
    let density = file.material().map(|m| m.density).unwrap_or(0.0);
    let every = a.output_every.unwrap_or(10);
    let resample = *file.scene.output.resample.get_ref();
    let write_vtus = file.scene.output.vtu && every > 0;
    let mut result = TransientResult {
        status: RunStatus::Converged,
        analysis: "dynamic".into(),
        program_version: PROGRAM_VERSION.to_string(),
        scene_hash: text_hash(&file.source),
        scene: file.path.display().to_string(),
        title: file.scene.title.clone(),
        variant: built.variant.name().to_string(),
        unknowns: model.n_unknowns(),
        options: options.clone(),
        steps: 0,
        time: 0.0,
        newton_iterations: 0,
        factorizations: 0,
        held_factorization_solves: 0,
        round_off_limited_steps: 0,
        rejected_steps: 0,
        step_range: (0.0, 0.0),
        initial_energy: None,
        final_energy: None,
        energy_drift: 0.0,
        seconds_per_step: 0.0,
        static_seconds: 0.0,
        vtu_files: 0,
        constraints: Vec::new(),
        max_constraint_violation: 0.0,
        error: None,
        peak_memory_bytes: None,
    };
    let constraints = match file
        .constraints(built)
        .map_err(|e| e.to_string())
        .and_then(|c| ConstraintSet::new(model, c))
    {
        Ok(c) => c,
        Err(e) => {
            result.status = RunStatus::Failed;
            result.error = Some(e);
            return result;
        }
    };
    result.constraints = constraints.names();
    let (d0, v0, static_seconds) = match initial_state(file, built) {
        Ok(s) => s,
        Err(e) => {
            result.status = RunStatus::Failed;
            result.error = Some(e);
            return result;
        }
    };
    result.static_seconds = static_seconds;
    let end = options.end_time;
    let history = a
        .load_history
        .as_ref()
        .map(|s| s.get_ref().clone())
        .unwrap_or_else(|| "constant".into());
    let load_factor = move |t: f64| match history.as_str() {
        "ramp" => (t / end).min(1.0),
        "off" => 0.0,
        _ => 1.0,
    };
    let mut csv =
        String::from("time,kinetic,strain,external_work,dissipated,total,px,py,pz,lx,ly,lz,iterations\n");
    let mut pvd: Vec<(f64, String)> = Vec::new();
    let mut output_error = None;
    let mut step = 0usize;
    let mut first: Option<StepEnergy> = None;
    let mut drift = 0.0f64;
    let t_start = Instant::now();
    let mut observer = |s: &ancf_solvers::dynamics::DynamicState, e: &StepEnergy| {
        let mut v_global = vec![0.0; model.n_coordinates()];
        for (i, x) in s.velocity.iter().enumerate() {
            if let Some(c) = model.coordinate_of_unknown(i) {
                v_global[c] = *x;
            }
        }
        let (p, l) = model.momentum(density, &model.coordinates(&s.displacement), &v_global);
        let _ = writeln!(
            csv,
            "{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
            s.time,
            e.kinetic,
            e.strain,
            e.external_work,
            e.dissipated,
            e.total,
            p[0],
            p[1],
            p[2],
            l[0],
            l[1],
            l[2],
            e.iterations
        );
        let e0 = *first.get_or_insert(*e);
        let scale = (e0.kinetic + e0.strain)
            .max(e.kinetic + e.strain)
            .max(f64::MIN_POSITIVE);
        drift = drift.max((e.total - e0.total).abs() / scale);
        if write_vtus && step.is_multiple_of(every) && output_error.is_none() {
            let name = format!("step-{step:06}.vtu");
            let grid = deformed_grid(built, &model.coordinates(&s.displacement), resample);
            match write_vtu(&out.join(&name), &grid) {
                Ok(()) => pvd.push((s.time, name)),
                Err(err) => output_error = Some(format!("writing {}: {err}", out.join(&name).display())),
            }
        }
        if log && step.is_multiple_of(every.max(1)) {
            eprintln!(
                "[{:8.2} s] t = {:.6e} s ({:5.1} %) step {step}: kinetic {:.4e}, strain {:.4e}, total {:.6e}, {} iteration(s)",
                t_start.elapsed().as_secs_f64(),
                s.time,
                100.0 * s.time / end,
                e.kinetic,
                e.strain,
                e.total,
                e.iterations
            );
        }
        step += 1;
        if cancel.is_some_and(|c| c.load(Ordering::SeqCst)) {
            StepControl::Stop
        } else {
            StepControl::Continue
        }
    };
    let outcome = integrate_constrained(
        model,
        &constraints,
        density,
        &d0,
        &v0,
        &load_factor,
        &options,
        &mut observer,
    );
    match outcome {
        Ok(sol) => {
            result.steps = sol.steps;
            result.time = sol.state.time;
            result.newton_iterations = sol.iterations;
            result.factorizations = sol.factorizations;
            result.held_factorization_solves = sol.held_factorization_solves;
            result.round_off_limited_steps = sol.round_off_limited_steps;
            result.rejected_steps = sol.rejected_steps;
            result.step_range = sol.step_range;
            result.initial_energy = sol.energies.first().copied();
            result.final_energy = sol.energies.last().copied();
            result.seconds_per_step = sol.seconds_per_step;
            result.max_constraint_violation = sol.max_constraint_violation;
            if sol.state.time < end * (1.0 - 1e-12) {
                result.status = RunStatus::Interrupted;
            }
        }
        Err(e) => {
            result.status = RunStatus::Failed;
            result.time = e.time;
            result.error = Some(e.to_string());
        }
    }
    result.energy_drift = drift;
    result.vtu_files = pvd.len();
    if let Err(e) = crate::output::write_atomically(&out.join("energy.csv"), |w| w.write_all(csv.as_bytes()))
    {
        output_error.get_or_insert(format!("writing energy.csv: {e}"));
    }
    if write_vtus {
        let steps: Vec<(f64, &str)> = pvd.iter().map(|(t, n)| (*t, n.as_str())).collect();
        if let Err(e) = write_pvd(&out.join("dynamic.pvd"), &steps) {
            output_error.get_or_insert(format!("writing dynamic.pvd: {e}"));
        }
    }
    if let Some(e) = output_error {
        result.error.get_or_insert(e);
        result.status = RunStatus::Failed;
    }
    result.peak_memory_bytes = peak_memory_bytes();
    result
}

impl TransientResult {
    /// A summary for the terminal.
    pub fn summary(&self) -> String {
        let scheme = match self.options.scheme {
            ancf_solvers::dynamics::Scheme::GeneralizedAlpha => "generalized-α",
            ancf_solvers::dynamics::Scheme::EnergyMomentum => "energy–momentum",
        };
        let mut s = format!(
            "{}: {} ({} unknowns), dynamic analysis ({scheme}, ρ∞ = {}, h = {} s)\n",
            self.scene, self.variant, self.unknowns, self.options.spectral_radius, self.options.time_step
        );
        s += &format!(
            "  {:?}: {} steps to t = {} s, {} Newton iterations ({:.2} per step; {} factorizations, {} corrections \
             with an earlier one), {:.3e} s per step\n",
            self.status,
            self.steps,
            self.time,
            self.newton_iterations,
            self.newton_iterations as f64 / self.steps.max(1) as f64,
            self.factorizations,
            self.held_factorization_solves,
            self.seconds_per_step
        );
        if let (Some(a), Some(b)) = (self.initial_energy, self.final_energy) {
            s += &format!(
                "  energy: kinetic {:.6e} → {:.6e}, strain {:.6e} → {:.6e}, work of loads {:.6e}, dissipated {:.6e}; \
                 largest drift of the total {:.2e}\n",
                a.kinetic, b.kinetic, a.strain, b.strain, b.external_work, b.dissipated, self.energy_drift
            );
        }
        if let Some(a) = &self.options.adaptive {
            s += &format!(
                "  adaptive steps (tolerance {:e}): {:.3e} to {:.3e} s, {} rejected\n",
                a.tolerance, self.step_range.0, self.step_range.1, self.rejected_steps
            );
        }
        if self.round_off_limited_steps > 0 {
            s += &format!(
                "  warning: {} step(s) accepted at the residual's round-off floor\n",
                self.round_off_limited_steps
            );
        }
        if let Some(e) = &self.error {
            s += &format!("  error: {e}\n");
        }
        s
    }
}
