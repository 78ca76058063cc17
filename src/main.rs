//! The `ancf` command-line tool: `run`, `check` and `study`.

use ancf::run::{default_out_dir, deformed_grid, prepare_output_dir, solve};
use ancf::scene::SceneFile;
use ancf::study;
use ancf_core::system::StaticSystem;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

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
        } => run(scene, out, force, quiet),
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

fn run(scene: PathBuf, out: Option<PathBuf>, force: bool, quiet: bool) -> Result<(), String> {
    let t = Instant::now();
    let file = SceneFile::read(&scene).map_err(|e| e.to_string())?;
    let out = out.unwrap_or_else(|| default_out_dir(&scene));
    let mut files = vec!["result.json"];
    if file.scene.output.vtu {
        files.push("deformed.vtu");
    }
    prepare_output_dir(&out, force, &files)?;
    let built = file.build().map_err(|e| e.to_string())?;
    let build_seconds = t.elapsed().as_secs_f64();
    let bar = if !quiet && std::io::stderr().is_terminal() {
        let pb = ProgressBar::new(1000);
        pb.set_style(
            ProgressStyle::with_template("{spinner} load {bar:30} {percent:>3}% {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(pb)
    } else {
        None
    };
    let mut observer = |p: &ancf_solvers::Progress| {
        if let Some(pb) = &bar {
            pb.set_position((p.converged_load_factor * 1000.0) as u64);
            pb.set_message(format!(
                "step {} iteration {} |r| = {:.2e}",
                p.step, p.iteration, p.residual_norm
            ));
        }
    };
    let (mut result, q) = solve(&file, &built, build_seconds, Some(&mut observer));
    if let Some(pb) = &bar {
        pb.finish_and_clear();
    }
    let t_out = Instant::now();
    if file.scene.output.vtu {
        let m = file.scene.output.resample.clamp(1, 64);
        let grid = deformed_grid(&built, &q, m);
        ancf::output::vtu::write_vtu(&out.join("deformed.vtu"), &grid)
            .map_err(|e| format!("writing deformed.vtu: {e}"))?;
    }
    result.timings.output = t_out.elapsed().as_secs_f64();
    let json = serde_json::to_string_pretty(&result).map_err(|e| e.to_string())?;
    std::fs::write(out.join("result.json"), json).map_err(|e| format!("writing result.json: {e}"))?;
    if !quiet {
        print!("{}", result.summary());
        println!("  wrote {}", out.display());
    }
    match &result.error {
        None => Ok(()),
        Some(e) => Err(format!("the solve did not reach the full load: {e}")),
    }
}
