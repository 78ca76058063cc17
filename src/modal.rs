//! `ancf run` for `analysis.kind = "eigen"`: natural frequencies and mode shapes
//! (`ancf_solvers::eigen`), written to `result.json`, a printed frequency table and one
//! `.vtu` per mode with a `.pvd` collection (`modes.pvd`, the mode number as "time").

use crate::output::vtu::{write_pvd, write_vtu};
use crate::run::{deformed_grid, peak_memory_bytes, text_hash, RunStatus, PROGRAM_VERSION};
use crate::scene::{BuiltScene, SceneFile};
use ancf_core::system::StaticSystem;
use ancf_solvers::eigen::{solve_eigen, EigenMethod, EigenOptions, EigenSolution};
use ancf_solvers::solve_static;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// One mode in `result.json`.
#[derive(Clone, Debug, Serialize)]
pub struct ModeResult {
    /// 1-based, in the order of the table (by increasing `ω²` for the lowest modes).
    pub mode: usize,
    /// `f` [Hz] (negative: `ω²` < 0, an unstable direction of a prestressed state).
    pub frequency: f64,
    /// `ω²` [1/s²].
    pub omega_squared: f64,
    /// A zero-energy mode (`|ω²|` at round-off level): rigid-body, or spurious.
    pub rigid: bool,
    /// Backward error `‖K φ − ω² M φ‖₂ / ((‖K‖_∞ + |ω²| ‖M‖_∞) ‖φ‖₂)`.
    pub relative_residual: f64,
    /// The mode's `.vtu`, if written.
    pub vtu: Option<String>,
}

/// `result.json` of an eigen analysis.
#[derive(Clone, Debug, Serialize)]
pub struct ModalResult {
    /// `converged` or `failed`.
    pub status: RunStatus,
    /// Always `eigen`.
    pub analysis: String,
    /// Version of the program that wrote this file.
    pub program_version: String,
    /// `fnv1a64:` hash of the scene file's text.
    pub scene_hash: String,
    /// Units of the numbers below.
    pub units: String,
    /// The scene file.
    pub scene: String,
    /// The scene's title.
    pub title: Option<String>,
    /// The element variant.
    pub variant: String,
    /// Number of elements.
    pub elements: usize,
    /// Number of nodes.
    pub nodes: usize,
    /// Number of unknowns.
    pub unknowns: usize,
    /// `reference` or `loaded equilibrium` (prestress).
    pub about: String,
    /// `dense` or `sparse`.
    pub method: Option<EigenMethod>,
    /// The spectral shift `σ` [1/s²].
    pub sigma: f64,
    /// The modes.
    pub modes: Vec<ModeResult>,
    /// How many of them are zero-energy (rigid-body or spurious) modes.
    pub rigid_modes: usize,
    /// Sparse path: the Sturm count confirmed no eigenvalue in the range was missed.
    pub sturm_verified: bool,
    /// Sparse path: Krylov basis size.
    pub subspace: usize,
    /// Sparse path: applications of `(K − σM)⁻¹ M`.
    pub operator_applications: usize,
    /// What failed, if anything.
    pub error: Option<String>,
    /// Build, prestress solve, assembly, eigensolution, output [s].
    pub timings: ModalTimings,
    /// Peak resident memory of the process [bytes] (Linux `VmHWM`), if available.
    pub peak_memory_bytes: Option<u64>,
}

/// Seconds per phase of an eigen run.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ModalTimings {
    /// Scene parsing and model build.
    pub build: f64,
    /// The static solve of a prestressed analysis (0 otherwise).
    pub prestress: f64,
    /// Assembly of `K` and `M`.
    pub assembly: f64,
    /// Factorization and eigensolution.
    pub eigen: f64,
    /// VTU output.
    pub output: f64,
}

impl ModalResult {
    /// The frequency table for the terminal.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{}: {} ({} elements, {} unknowns), eigen analysis about the {}\n",
            self.scene, self.variant, self.elements, self.unknowns, self.about
        );
        if let Some(e) = &self.error {
            s += &format!("  error: {e}\n");
            return s;
        }
        s += "  mode  frequency [Hz]      omega^2 [1/s^2]   residual\n";
        for m in &self.modes {
            s += &format!(
                "  {:>4}  {:>14.6}  {:>19.9e}   {:.1e}{}\n",
                m.mode,
                m.frequency,
                m.omega_squared,
                m.relative_residual,
                if m.rigid {
                    "  zero-energy (rigid-body) mode"
                } else {
                    ""
                }
            );
        }
        s += &format!(
            "  {} mode(s), {} rigid, {} path{}, {:.3} s (eigen {:.3} s)\n",
            self.modes.len(),
            self.rigid_modes,
            match self.method {
                Some(EigenMethod::Sparse) => "sparse shift-invert Lanczos",
                _ => "dense",
            },
            if self.method == Some(EigenMethod::Sparse) {
                format!(
                    " ({} vectors, Sturm check {})",
                    self.subspace,
                    if self.sturm_verified {
                        "passed"
                    } else {
                        "not available"
                    }
                )
            } else {
                String::new()
            },
            self.timings.build + self.timings.prestress + self.timings.assembly + self.timings.eigen,
            self.timings.eigen
        );
        s
    }
}

/// Solve the eigenproblem of a built scene: about the reference, or (with
/// `analysis.prestress`) about the loaded static equilibrium. Returns the result, the
/// solution and the state's unknowns.
pub fn solve_modes(
    file: &SceneFile,
    built: &BuiltScene,
    build_seconds: f64,
) -> (ModalResult, Option<EigenSolution>, Vec<f64>) {
    let model = &built.model;
    let options = file.scene.analysis.eigen_options();
    let density = file.material().map(|m| m.density).unwrap_or(0.0);
    let mut timings = ModalTimings {
        build: build_seconds,
        ..Default::default()
    };
    let prestress = file.scene.analysis.prestress;
    let (state, lambda, error) = if prestress {
        let t = Instant::now();
        let r = crate::run::preflight(built).and_then(|_| {
            solve_static(model, &file.scene.analysis.newton, None)
                .map_err(|e| format!("the prestressing static solve failed: {e}"))
        });
        timings.prestress = t.elapsed().as_secs_f64();
        match r {
            Ok(s) => (s.unknowns, 1.0, None),
            Err(e) => (model.initial_unknowns(), 0.0, Some(e)),
        }
    } else {
        (model.initial_unknowns(), 0.0, None)
    };
    let solution = match error {
        Some(e) => Err(e),
        None if model.n_unknowns() == 0 => Err(format!(
            "nothing to solve: the supports fix every one of the model's {} coordinates",
            model.n_coordinates()
        )),
        None => solve_eigen(model, &state, lambda, density, &options).map_err(|e| e.to_string()),
    };
    let mut result = ModalResult {
        status: RunStatus::Converged,
        analysis: "eigen".into(),
        program_version: PROGRAM_VERSION.to_string(),
        scene_hash: text_hash(&file.source),
        units: "frequencies in Hz and ω² in 1/s² for the scene's consistent SI units (kg, m, s, N, Pa)"
            .into(),
        scene: file.path.display().to_string(),
        title: file.scene.title.clone(),
        variant: built.variant.name().to_string(),
        elements: model.n_elements(),
        nodes: model.n_nodes(),
        unknowns: model.n_unknowns(),
        about: if prestress {
            "loaded equilibrium"
        } else {
            "reference"
        }
        .into(),
        method: None,
        sigma: f64::NAN,
        modes: Vec::new(),
        rigid_modes: 0,
        sturm_verified: false,
        subspace: 0,
        operator_applications: 0,
        error: None,
        timings,
        peak_memory_bytes: None,
    };
    let solution = match solution {
        Ok(s) => s,
        Err(e) => {
            result.status = RunStatus::Failed;
            result.error = Some(e);
            result.peak_memory_bytes = peak_memory_bytes();
            return (result, None, state);
        }
    };
    result.method = Some(solution.method);
    result.sigma = solution.sigma;
    result.sturm_verified = solution.sturm_verified;
    result.subspace = solution.subspace;
    result.operator_applications = solution.operator_applications;
    result.timings.assembly = solution.assembly_seconds;
    result.timings.eigen = solution.solve_seconds;
    result.rigid_modes = solution.modes.iter().filter(|m| m.rigid).count();
    result.modes = solution
        .modes
        .iter()
        .enumerate()
        .map(|(i, m)| ModeResult {
            mode: i + 1,
            frequency: m.frequency,
            omega_squared: m.omega_squared,
            rigid: m.rigid,
            relative_residual: m.relative_residual,
            vtu: None,
        })
        .collect();
    result.peak_memory_bytes = peak_memory_bytes();
    (result, Some(solution), state)
}

/// The global coordinates `q(u) + a φ`, with the amplitude `a` chosen so that the largest
/// nodal position displacement is `fraction` of the model's diagonal (a mode's scale is
/// arbitrary; this keeps the shape visible).
pub fn mode_coordinates(built: &BuiltScene, state: &[f64], shape: &[f64], fraction: f64) -> Vec<f64> {
    let model = &built.model;
    let zero = vec![0.0; shape.len()];
    let base = model.coordinates(state);
    let q0 = model.coordinates(&zero);
    let q1 = model.coordinates(shape);
    // q(φ) − q(0): the mode over all coordinates (zero at the fixed ones).
    let phi: Vec<f64> = q1.iter().zip(&q0).map(|(a, b)| a - b).collect();
    let (mut lo, mut hi, mut umax) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3], 0.0f64);
    for (k, v) in model.nodal_vectors().iter().enumerate() {
        if v.functional == (0, 0, 0) {
            let d = (phi[3 * k].powi(2) + phi[3 * k + 1].powi(2) + phi[3 * k + 2].powi(2)).sqrt();
            umax = umax.max(d);
            for a in 0..3 {
                lo[a] = lo[a].min(base[3 * k + a]);
                hi[a] = hi[a].max(base[3 * k + a]);
            }
        }
    }
    let diag = (0..3).map(|a| (hi[a] - lo[a]).powi(2)).sum::<f64>().sqrt();
    let amp = if umax > 0.0 { fraction * diag / umax } else { 0.0 };
    base.iter().zip(&phi).map(|(b, p)| b + amp * p).collect()
}

/// Write one `.vtu` per mode (`mode-NN.vtu`) and `modes.pvd`; records the file names in
/// `result`.
pub fn write_mode_files(
    out: &Path,
    built: &BuiltScene,
    state: &[f64],
    solution: &EigenSolution,
    resample: usize,
    result: &mut ModalResult,
) -> Result<(), String> {
    let mut names = Vec::new();
    for (i, m) in solution.modes.iter().enumerate() {
        let q = mode_coordinates(built, state, &m.shape, 0.1);
        let grid = deformed_grid(built, &q, resample);
        let name = format!("mode-{:02}.vtu", i + 1);
        write_vtu(&out.join(&name), &grid)
            .map_err(|e| format!("writing {}: {e}", out.join(&name).display()))?;
        result.modes[i].vtu = Some(name.clone());
        names.push(name);
    }
    let steps: Vec<(f64, &str)> = names
        .iter()
        .enumerate()
        .map(|(i, n)| ((i + 1) as f64, n.as_str()))
        .collect();
    write_pvd(&out.join("modes.pvd"), &steps).map_err(|e| format!("writing modes.pvd: {e}"))
}

/// The output files an eigen run may write (for the overwrite check).
pub fn output_files(options: &EigenOptions) -> Vec<String> {
    let mut v = vec!["result.json".to_string(), "modes.pvd".to_string()];
    v.extend((1..=options.modes).map(|i| format!("mode-{i:02}.vtu")));
    v
}
