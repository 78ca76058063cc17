//! The `ancf` command-line tool: `run`, `check`, `study`, `variants`, `init` and `reference`.

use ancf::run::{
    default_out_dir, preflight, prepare_output_dir, solve_cancellable, text_hash, RunResult, RunStatus,
    RunWarning, PROGRAM_VERSION, UNITS_NOTE,
};
use ancf::scene::SceneFile;
use ancf::study;
use ancf_core::system::StaticSystem;
use ancf_elements::registry::Registry;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Counts the bytes one element keeps, for the size estimate (off otherwise).
#[global_allocator]
static ALLOCATOR: ancf::alloc::CountingAllocator = ancf::alloc::CountingAllocator;

/// Set by the SIGINT handler: the solve stops at the next iteration.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[derive(Parser)]
#[command(
    name = "ancf",
    version,
    about = "ANCF plate and shell finite elements: static nonlinear, eigen and dynamic analysis",
    after_help = "Examples:\n  ancf variants                          list element variants, options, references\n  \
                  ancf init --variant shell8 plate.toml   write a commented starting scene\n  \
                  ancf check plate.toml                  validate a scene without solving it\n  \
                  ancf run scenes/ss-plate.toml          solve; writes out/ss-plate/result.json and .vtu\n  \
                  ancf study scenes/b1.study.toml        run a sweep; writes tables and plots\n\n\
                  The scene format is documented in docs/scenes.md (`ancf reference` regenerates it)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a scene; write result.json and deformed.vtu.
    ///
    /// Example: `ancf run scenes/ss-plate.toml` writes out/ss-plate/; a second run refuses to
    /// overwrite it unless given --force.
    Run {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Output directory (default: out/<scene name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite existing output files.
        #[arg(long)]
        force: bool,
        /// Print nothing but errors.
        #[arg(long, short)]
        quiet: bool,
        /// Print one log line per load step to stderr, also on a terminal (the default
        /// without a terminal; on a terminal the default is a progress bar).
        #[arg(long, conflicts_with = "quiet")]
        progress: bool,
        /// Refuse models whose estimated memory exceeds this (e.g. 64G, 512M; default: the
        /// available memory; `none`: no limit).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
    },
    /// Validate a scene without solving it (names, options, mesh, supports, loads).
    ///
    /// Example: `ancf check scenes/b5-thin-sd.toml`.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Refuse models whose estimated memory exceeds this (e.g. 64G, 512M; default: the
        /// available memory; `none`: no limit).
        #[arg(long, value_name = "SIZE")]
        max_memory: Option<String>,
    },
    /// Run a sweep over meshes, variants, rules and loads; write a table and plots.
    ///
    /// Example: `ancf study scenes/b1.study.toml --force` regenerates docs/benchmarks/b1.md.
    Study {
        /// The study file (TOML).
        study: PathBuf,
        /// Output directory (default: the study's `output` setting).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Overwrite existing output files.
        #[arg(long)]
        force: bool,
        /// Parallel cases (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// List the element variants: nodes, nodal vectors, family options with their defaults,
    /// references; and the EAS spaces.
    Variants,
    /// Write a commented starting scene for a variant (a cantilever strip) to FILE, or to
    /// standard output without FILE.
    ///
    /// Example: `ancf init --variant shell8 strip.toml && ancf check strip.toml`.
    Init {
        /// The element variant (see `ancf variants`).
        #[arg(long, default_value = "thin48-c1")]
        variant: String,
        /// The scene file to write (refused if it exists, unless --force).
        file: Option<PathBuf>,
        /// Overwrite FILE if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Print the scene-format reference generated from the declarations and the registry
    /// (the content of docs/scenes.md).
    Reference,
    /// Write the assembled tangent of a scene at the reference configuration (the first
    /// Newton iteration's) as a symmetric Matrix Market file, for other direct solvers.
    ///
    /// Example: `ancf export-tangent scenes/ss-plate-64.toml K64.mtx`.
    ExportTangent {
        /// The scene file (TOML).
        scene: PathBuf,
        /// The Matrix Market file to write.
        out: PathBuf,
        /// Overwrite OUT if it exists.
        #[arg(long)]
        force: bool,
    },
    /// Time ancf's sparse LDLᵀ factorization of a symmetric Matrix Market matrix (minimum
    /// over repetitions) for each fill-reducing ordering and thread count.
    ///
    /// Example: `ancf factor-bench K64.mtx --threads 1,2 --repeat 5`.
    FactorBench {
        /// The Matrix Market file (e.g. from `ancf export-tangent`).
        matrix: PathBuf,
        /// Orderings, comma separated (auto, scalar_amd, node_amd, node_nested_dissection;
        /// default: all).
        #[arg(long, value_delimiter = ',')]
        ordering: Vec<String>,
        /// Numeric factorizations, comma separated (tree_parallel, faer; default
        /// tree_parallel).
        #[arg(long, value_delimiter = ',', default_value = "tree_parallel")]
        numeric: Vec<String>,
        /// Thread counts, comma separated (default 1).
        #[arg(long, value_delimiter = ',', default_value = "1")]
        threads: Vec<usize>,
        /// Repetitions of each factorization (the minimum time is reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            scene,
            out,
            force,
            quiet,
            progress,
            max_memory,
        } => match memory_limit(max_memory.as_deref())
            .and_then(|limit| run(scene, out, force, quiet, progress, limit))
        {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Check { scene, max_memory } => {
            memory_limit(max_memory.as_deref()).and_then(|limit| check(scene, limit))
        }
        Command::Study {
            study,
            out,
            force,
            jobs,
        } => study::run_study_file(&study, out.as_deref(), force, jobs).map(|summary| print!("{summary}")),
        Command::Variants => {
            print!("{}", ancf::reference::variants_text(&Registry::standard()));
            Ok(())
        }
        Command::Init { variant, file, force } => init(&variant, file, force),
        Command::Reference => {
            print!("{}", ancf::reference::scene_reference(&Registry::standard()));
            Ok(())
        }
        Command::ExportTangent { scene, out, force } => {
            ancf::factor_bench::export_tangent(&scene, &out, force).map(|s| println!("{s}"))
        }
        Command::FactorBench {
            matrix,
            ordering,
            numeric,
            threads,
            repeat,
            json,
        } => factor_bench(&matrix, &ordering, &numeric, &threads, repeat, json),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn factor_bench(
    matrix: &Path,
    ordering: &[String],
    numeric: &[String],
    threads: &[usize],
    repeat: usize,
    json: bool,
) -> Result<(), String> {
    let orderings = if ordering.is_empty() {
        ancf_solvers::FillOrdering::ALL.to_vec()
    } else {
        ordering
            .iter()
            .map(|o| ancf::factor_bench::parse_ordering(o))
            .collect::<Result<Vec<_>, _>>()?
    };
    let numerics = numeric
        .iter()
        .map(|n| ancf::factor_bench::parse_numeric(n))
        .collect::<Result<Vec<_>, _>>()?;
    let timings = ancf::factor_bench::factor_bench(matrix, &orderings, &numerics, threads, repeat)?;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&timings).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", ancf::factor_bench::timing_table(&timings));
    }
    Ok(())
}

fn init(variant: &str, file: Option<PathBuf>, force: bool) -> Result<(), String> {
    let text = ancf::reference::init_scene(&Registry::standard(), variant).map_err(|e| e.to_string())?;
    match file {
        None => print!("{text}"),
        Some(path) => {
            if path.exists() && !force {
                return Err(format!("{} exists; pass --force to overwrite it", path.display()));
            }
            std::fs::write(&path, text).map_err(|e| format!("writing {}: {e}", path.display()))?;
            println!(
                "wrote {} (check it with `ancf check {}`)",
                path.display(),
                path.display()
            );
        }
    }
    Ok(())
}

/// The memory limit: `--max-memory SIZE`, `none`, or by default the available memory.
fn memory_limit(arg: Option<&str>) -> Result<Option<u64>, String> {
    match arg {
        None => Ok(ancf::size::available_memory_bytes()),
        Some(s) if s.eq_ignore_ascii_case("none") => Ok(None),
        Some(s) => ancf::size::parse_bytes(s)
            .map(Some)
            .map_err(|e| format!("--max-memory: {e}")),
    }
}

fn check(scene: PathBuf, limit: Option<u64>) -> Result<(), String> {
    let file = SceneFile::read(&scene).map_err(|e| e.to_string())?;
    let registry = Registry::standard();
    let estimate = file.estimate(&registry).map_err(|e| e.to_string())?;
    println!("{}: estimate: {estimate}", scene.display());
    if let Some(limit) = limit {
        file.check_memory(&estimate, limit).map_err(|e| e.to_string())?;
    }
    let built = file.build_limited(&registry, None).map_err(|e| e.to_string())?;
    // A static solve (also the prestress of an eigen analysis) needs supports and a load;
    // free vibration needs neither.
    let a = &file.scene.analysis;
    let needs_static = match a.kind.get_ref().as_str() {
        "eigen" => a.prestress,
        "dynamic" => a.initial_state.as_ref().is_some_and(|s| s.get_ref() == "static"),
        _ => true,
    };
    if needs_static {
        preflight(&built)?;
    }
    println!(
        "{}: ok ({}, {} elements, {} nodes, {} unknowns)",
        scene.display(),
        built.variant.name(),
        built.model.n_elements(),
        built.model.n_nodes(),
        built.model.n_unknowns()
    );
    Ok(())
}

/// `result.json` before the solve: marks the folder as belonging to a run in progress
/// (so a killed run never leaves an older, complete-looking result behind) and proves the
/// folder writable before any work is done.
fn write_marker(out: &Path, file: &SceneFile, status: &str, error: Option<&str>) -> Result<(), String> {
    let marker = serde_json::json!({
        "status": status,
        "program_version": PROGRAM_VERSION,
        "scene_hash": text_hash(&file.source),
        "units": UNITS_NOTE,
        "scene": file.path.display().to_string(),
        "error": error,
    });
    write_json(&out.join("result.json"), &marker)
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), String> {
    let json = serde_json::to_string_pretty(value).map_err(|e| e.to_string())?;
    ancf::output::write_atomically(path, |w| w.write_all(json.as_bytes()))
        .map_err(|e| format!("writing {}: {e}", path.display()))
}

fn run(
    scene: PathBuf,
    out: Option<PathBuf>,
    force: bool,
    quiet: bool,
    progress: bool,
    max_memory: Option<u64>,
) -> Result<ExitCode, String> {
    let t = Instant::now();
    let file = SceneFile::read(&scene).map_err(|e| e.to_string())?;
    let out = out.unwrap_or_else(|| default_out_dir(&scene));
    if file.scene.analysis.kind.get_ref() == "eigen" {
        return run_eigen(file, t, out, force, quiet);
    }
    if file.scene.analysis.kind.get_ref() == "dynamic" {
        return run_dynamic(file, out, force, quiet);
    }
    if file.scene.analysis.kind.get_ref() == "ale" {
        return run_ale(file, out, force, quiet);
    }
    let files = ["result.json", "deformed.vtu"];
    let files = if file.scene.output.vtu {
        &files[..]
    } else {
        &files[..1]
    };
    prepare_output_dir(&out, force, files)?;
    // Before any work: the folder is writable, and no result of an earlier run remains.
    write_marker(&out, &file, "running", None)
        .map_err(|e| format!("the output folder {} is not writable: {e}", out.display()))?;
    let stale_vtu = out.join("deformed.vtu");
    if stale_vtu.is_file() {
        std::fs::remove_file(&stale_vtu)
            .map_err(|e| format!("removing the old {}: {e}", stale_vtu.display()))?;
    }
    let built = match file
        .build_limited(&Registry::standard(), max_memory)
        .map_err(|e| e.to_string())
        .and_then(|b| preflight(&b).map(|_| b))
    {
        Ok(b) => b,
        Err(e) => {
            let _ = write_marker(&out, &file, "failed", Some(&e));
            return Err(e);
        }
    };
    let build_seconds = t.elapsed().as_secs_f64();
    let on_terminal = std::io::stderr().is_terminal();
    let bar = if !quiet && !progress && on_terminal {
        let pb = ProgressBar::new(1000);
        pb.set_style(
            ProgressStyle::with_template("{spinner} load {bar:30} {percent:>3}% {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(pb)
    } else {
        None
    };
    let log_lines = !quiet && (progress || !on_terminal);
    // Ctrl-C ends the solve cleanly at the next iteration; a second one exits at once.
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    let t_solve = Instant::now();
    let mut cuts = 0usize;
    let mut observer = |p: &ancf_solvers::Progress| {
        use ancf_solvers::ProgressEvent;
        if p.event == ProgressEvent::StepCut {
            cuts += 1;
        }
        if let Some(pb) = &bar {
            pb.set_position((p.converged_load_factor * 1000.0) as u64);
            pb.set_message(format!(
                "step {} → λ = {:.4} iteration {} |r| = {:.2e}, {cuts} cut(s)",
                p.step, p.target_load_factor, p.iteration, p.residual_norm
            ));
        }
        if log_lines {
            match p.event {
                ProgressEvent::StepConverged => eprintln!(
                    "[{:8.2} s] step {}: λ = {:.6} converged in {} iteration(s), |r| = {:.3e}",
                    t_solve.elapsed().as_secs_f64(),
                    p.step,
                    p.converged_load_factor,
                    p.iteration,
                    p.residual_norm
                ),
                ProgressEvent::StepCut => eprintln!(
                    "[{:8.2} s] step {}: λ = {:.6} failed (|r| = {:.3e}); cutting the load step, \
                     restarting from λ = {:.6}",
                    t_solve.elapsed().as_secs_f64(),
                    p.step,
                    p.target_load_factor,
                    p.residual_norm,
                    p.converged_load_factor
                ),
                ProgressEvent::Iteration => {}
            }
        }
    };
    let (mut result, q) = solve_cancellable(
        &file,
        &built,
        build_seconds,
        Some(&mut observer),
        Some(&INTERRUPTED),
    );
    if let Some(pb) = &bar {
        pb.finish_and_clear();
    }
    // result.json first, complete; then the VTU; then result.json again with the output
    // timing (and the VTU failure, if any).
    write_json(&out.join("result.json"), &result)?;
    let t_out = Instant::now();
    let mut vtu_error = None;
    // Strain and stress recovery, only when requested (checked when the scene was read).
    let stress = ancf::stress_output::recover_requested(&file, &built, &q, &mut result);
    if file.scene.output.vtu {
        // Checked to lie in 1 … MAX_RESAMPLE when the scene was built.
        let m = *file.scene.output.resample.get_ref();
        let grid = ancf::stress_output::output_grid(&built, &q, m, stress.as_ref());
        if let Err(e) = ancf::output::vtu::write_vtu(&out.join("deformed.vtu"), &grid) {
            let msg = format!("writing {}: {e}", out.join("deformed.vtu").display());
            result.warnings.push(RunWarning {
                kind: "output".into(),
                message: msg.clone(),
            });
            vtu_error = Some(msg);
        }
    }
    result.timings.output = t_out.elapsed().as_secs_f64();
    write_json(&out.join("result.json"), &result)?;
    if !quiet {
        print!("{}", result.summary());
        println!("  wrote {}", out.display());
    }
    finish(&result, vtu_error)
}

/// `ancf run` of an eigen scene: `result.json` (the marker first), the frequency table, one
/// VTU per mode and `modes.pvd`.
fn run_eigen(
    file: SceneFile,
    t: Instant,
    out: PathBuf,
    force: bool,
    quiet: bool,
) -> Result<ExitCode, String> {
    let options = file.scene.analysis.eigen_options();
    let files = ancf::modal::output_files(&options);
    let names: Vec<&str> = files.iter().map(String::as_str).collect();
    let names = if file.scene.output.vtu {
        &names[..]
    } else {
        &names[..1]
    };
    prepare_output_dir(&out, force, names)?;
    write_marker(&out, &file, "running", None)
        .map_err(|e| format!("the output folder {} is not writable: {e}", out.display()))?;
    for stale in &names[1..] {
        let p = out.join(stale);
        if p.is_file() {
            std::fs::remove_file(&p).map_err(|e| format!("removing the old {}: {e}", p.display()))?;
        }
    }
    let built = match file.build().map_err(|e| e.to_string()) {
        Ok(b) => b,
        Err(e) => {
            let _ = write_marker(&out, &file, "failed", Some(&e));
            return Err(e);
        }
    };
    let (mut result, solution, state) = ancf::modal::solve_modes(&file, &built, t.elapsed().as_secs_f64());
    write_json(&out.join("result.json"), &result)?;
    if let (Some(solution), true) = (&solution, file.scene.output.vtu) {
        let t_out = Instant::now();
        let m = *file.scene.output.resample.get_ref();
        if let Err(e) = ancf::modal::write_mode_files(&out, &built, &state, solution, m, &mut result) {
            result.error = Some(e);
            result.status = RunStatus::Failed;
        }
        result.timings.output = t_out.elapsed().as_secs_f64();
        write_json(&out.join("result.json"), &result)?;
    }
    if !quiet {
        print!("{}", result.summary());
        println!("  wrote {}", out.display());
    }
    match &result.error {
        Some(e) => Err(format!("the eigen analysis failed: {e}")),
        None => Ok(ExitCode::SUCCESS),
    }
}

/// `ancf run` of a dynamic scene: `result.json` (the marker first), `energy.csv`, a VTU
/// series with `dynamic.pvd`; one log line per output step on stderr unless quiet.
fn run_dynamic(file: SceneFile, out: PathBuf, force: bool, quiet: bool) -> Result<ExitCode, String> {
    prepare_output_dir(&out, force, &["result.json", "energy.csv", "dynamic.pvd"])?;
    write_marker(&out, &file, "running", None)
        .map_err(|e| format!("the output folder {} is not writable: {e}", out.display()))?;
    let built = match file.build().map_err(|e| e.to_string()) {
        Ok(b) => b,
        Err(e) => {
            let _ = write_marker(&out, &file, "failed", Some(&e));
            return Err(e);
        }
    };
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    let result = ancf::transient::run_transient(&file, &built, &out, !quiet, Some(&INTERRUPTED));
    write_json(&out.join("result.json"), &result)?;
    if !quiet {
        print!("{}", result.summary());
        println!("  wrote {}", out.display());
    }
    match (&result.error, result.status) {
        (Some(e), _) => Err(format!("the dynamic analysis failed: {e}")),
        (None, RunStatus::Interrupted) => Ok(ExitCode::from(130)),
        _ => Ok(ExitCode::SUCCESS),
    }
}

/// `ancf run` of an ALE scene (moving nodes): `result.json` (the marker first), `path.csv`,
/// `comparison.csv` and the two plots of [`ancf::ale_run`].
fn run_ale(file: SceneFile, out: PathBuf, force: bool, quiet: bool) -> Result<ExitCode, String> {
    prepare_output_dir(&out, force, &ancf::ale_run::OUTPUT_FILES)?;
    write_marker(&out, &file, "running", None)
        .map_err(|e| format!("the output folder {} is not writable: {e}", out.display()))?;
    let built = match file.build().map_err(|e| e.to_string()) {
        Ok(b) => b,
        Err(e) => {
            let _ = write_marker(&out, &file, "failed", Some(&e));
            return Err(e);
        }
    };
    let result = ancf::ale_run::run_ale(&file, &built, &out, !quiet);
    write_json(&out.join("result.json"), &result)?;
    if !quiet {
        print!("{}", result.summary());
        println!("  wrote {}", out.display());
    }
    match &result.error {
        Some(e) => Err(format!("the ALE analysis failed: {e}")),
        None => Ok(ExitCode::SUCCESS),
    }
}

fn finish(result: &RunResult, vtu_error: Option<String>) -> Result<ExitCode, String> {
    match (result.status, &result.error, vtu_error) {
        (RunStatus::Interrupted, _, _) => {
            eprintln!(
                "interrupted: result.json holds the last converged state (load factor {})",
                result.last_converged_load_factor
            );
            Ok(ExitCode::from(130))
        }
        (_, Some(e), _) => Err(format!("the solve did not reach the full load: {e}")),
        (_, None, Some(e)) => Err(e),
        _ => Ok(ExitCode::SUCCESS),
    }
}
