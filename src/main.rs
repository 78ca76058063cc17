//! The `ancf` command-line tool: `run`, `check` and `study`.

use ancf::run::{
    default_out_dir, deformed_grid, preflight, prepare_output_dir, solve_cancellable, text_hash, RunResult,
    RunStatus, RunWarning, PROGRAM_VERSION, UNITS_NOTE,
};
use ancf::scene::SceneFile;
use ancf::study;
use ancf_core::system::StaticSystem;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Set by the SIGINT handler: the solve stops at the next iteration.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

#[derive(Parser)]
#[command(
    name = "ancf",
    version,
    about = "ANCF plate and shell finite elements: static nonlinear analysis"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve a scene; write result.json and deformed.vtu.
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
    },
    /// Validate a scene without solving it.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
    },
    /// Run a sweep over meshes, variants, rules and loads; write a table and plots.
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
        } => match run(scene, out, force, quiet, progress) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Check { scene } => check(scene),
        Command::Study {
            study,
            out,
            force,
            jobs,
        } => study::run_study_file(&study, out.as_deref(), force, jobs).map(|summary| print!("{summary}")),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn check(scene: PathBuf) -> Result<(), String> {
    let file = SceneFile::read(&scene).map_err(|e| e.to_string())?;
    let built = file.build().map_err(|e| e.to_string())?;
    preflight(&built)?;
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
) -> Result<ExitCode, String> {
    let t = Instant::now();
    let file = SceneFile::read(&scene).map_err(|e| e.to_string())?;
    let out = out.unwrap_or_else(|| default_out_dir(&scene));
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
        .build()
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
    if file.scene.output.vtu {
        let m = file.scene.output.resample.clamp(1, 64);
        let grid = deformed_grid(&built, &q, m);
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
