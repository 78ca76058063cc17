//! The `ancf` command-line tool: `run`, `check`, `study`, `variants`, `init` and `reference`.

use ancf::run::{default_out_dir, deformed_grid, prepare_output_dir, solve};
use ancf::scene::SceneFile;
use ancf::study;
use ancf_core::system::StaticSystem;
use ancf_elements::registry::Registry;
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
    about = "ANCF plate and shell finite elements: static nonlinear analysis",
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
    },
    /// Validate a scene without solving it (names, options, mesh, supports, loads).
    ///
    /// Example: `ancf check scenes/b5-thin-sd.toml`.
    Check {
        /// The scene file (TOML).
        scene: PathBuf,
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
        Command::Variants => {
            print!("{}", ancf::reference::variants_text(&Registry::standard()));
            Ok(())
        }
        Command::Init { variant, file, force } => init(&variant, file, force),
        Command::Reference => {
            print!("{}", ancf::reference::scene_reference(&Registry::standard()));
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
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
