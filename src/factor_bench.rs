//! The assembled tangent of a scene in Matrix Market format (`ancf export-tangent`), and the
//! timing of our sparse `LDLᵀ` factorization on such a matrix (`ancf factor-bench`), so
//! that a reference direct solver can be timed on the same matrix in the same run
//! (`scripts/cholmod_factor.py`).

use std::io::{BufReader, BufWriter};
use std::path::Path;

use ancf_core::system::StaticSystem;
use ancf_elements::registry::Registry;
use ancf_solvers::factor_timing::{time_factorization, FactorizationTiming};
use ancf_solvers::matrix_market::{read_symmetric, write_symmetric};
use ancf_solvers::{FillOrdering, LinearSolverOptions, NumericFactorization};

use crate::run::preflight;
use crate::scene::SceneFile;

/// Writes the tangent `K(u₀)` of `scene` at the reference configuration under the whole
/// load (`λ = 1`: the tangent of the first Newton iteration of a one-step solve; it depends
/// on `λ` only through configuration-dependent loads) to `out` as a symmetric Matrix
/// Market file; returns a one-line summary.
pub fn export_tangent(scene: &Path, out: &Path, force: bool) -> Result<String, String> {
    if out.exists() && !force {
        return Err(format!("{} exists; pass --force to overwrite it", out.display()));
    }
    let file = SceneFile::read(scene).map_err(|e| e.to_string())?;
    let built = file
        .build_limited(&Registry::standard(), None)
        .map_err(|e| e.to_string())?;
    preflight(&built)?;
    let model = &built.model;
    if !model.tangent_is_symmetric() {
        return Err(format!(
            "{}: the tangent is not symmetric (a configuration-dependent load without a potential); \
             the symmetric Matrix Market export needs a symmetric tangent",
            scene.display()
        ));
    }
    let u = model.initial_unknowns();
    let pattern = model.pattern();
    let mut r = vec![0.0; model.n_unknowns()];
    let mut k = vec![0.0; pattern.nnz()];
    model
        .residual_and_tangent(&u, 1.0, &mut r, &mut k)
        .map_err(|e| e.to_string())?;
    let f = std::fs::File::create(out).map_err(|e| format!("creating {}: {e}", out.display()))?;
    let mut w = BufWriter::new(f);
    let comment = format!(
        "tangent K(u0) at the reference configuration, load factor 1, of {} ({} elements, {} unknowns)\n\
         written by ancf {} export-tangent",
        scene.display(),
        model.n_elements(),
        pattern.n,
        env!("CARGO_PKG_VERSION")
    );
    write_symmetric(&mut w, pattern, &k, &comment).map_err(|e| format!("writing {}: {e}", out.display()))?;
    std::io::Write::flush(&mut w).map_err(|e| format!("writing {}: {e}", out.display()))?;
    Ok(format!(
        "wrote {} ({} unknowns, {} stored entries)",
        out.display(),
        pattern.n,
        pattern.nnz()
    ))
}

/// Parses an ordering name ([`FillOrdering::name`]).
pub fn parse_ordering(name: &str) -> Result<FillOrdering, String> {
    FillOrdering::ALL
        .into_iter()
        .find(|o| o.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = FillOrdering::ALL.iter().map(|o| o.name()).collect();
            format!("unknown ordering `{name}` (one of {})", names.join(", "))
        })
}

/// Parses a numeric factorization name (`tree_parallel`, `faer`).
pub fn parse_numeric(name: &str) -> Result<NumericFactorization, String> {
    match name {
        "tree_parallel" => Ok(NumericFactorization::TreeParallel),
        "faer" => Ok(NumericFactorization::Faer),
        _ => Err(format!(
            "unknown numeric factorization `{name}` (tree_parallel or faer)"
        )),
    }
}

/// Times the factorization of the Matrix Market matrix `mtx` for each ordering and numeric
/// factorization on a rayon pool of each thread count (minima over `repetitions`).
pub fn factor_bench(
    mtx: &Path,
    orderings: &[FillOrdering],
    numerics: &[NumericFactorization],
    threads: &[usize],
    repetitions: usize,
) -> Result<Vec<FactorizationTiming>, String> {
    let f = std::fs::File::open(mtx).map_err(|e| format!("opening {}: {e}", mtx.display()))?;
    let (pattern, values) =
        read_symmetric(BufReader::new(f)).map_err(|e| format!("{}: {e}", mtx.display()))?;
    let mut out = Vec::new();
    for &t in threads {
        if t == 0 {
            return Err("--threads: a thread count must be at least 1".into());
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| format!("thread pool: {e}"))?;
        for &numeric in numerics {
            for &ordering in orderings {
                let options = LinearSolverOptions {
                    ordering,
                    numeric,
                    ..Default::default()
                };
                let timing = pool
                    .install(|| time_factorization(&pattern, &values, &options, repetitions))
                    .map_err(|e| format!("{} ({}): {e}", mtx.display(), ordering.name()))?;
                out.push(timing);
            }
        }
    }
    Ok(out)
}

/// The timings as a plain-text table.
pub fn timing_table(timings: &[FactorizationTiming]) -> String {
    let mut s = String::from(
        "numeric        ordering                threads  unknowns   nnz(L)      Gflop  supernodes  parallelism  analysis s  numeric s  solve s  backward err\n",
    );
    for t in timings {
        s.push_str(&format!(
            "{:<13}  {:<22}  {:>7}  {:>8}  {:>10.0}  {:>8.3}  {:>10}  {:>11.2}  {:>10.4}  {:>9.4}  {:>7.4}  {:>12.1e}\n",
            match t.numeric {
                NumericFactorization::TreeParallel => "tree_parallel",
                NumericFactorization::Faer => "faer",
            },
            t.ordering.name(),
            t.threads,
            t.n,
            t.statistics.factor_nonzeros,
            t.statistics.flops * 1e-9,
            t.statistics.supernodes,
            t.statistics.flops / t.statistics.critical_path_flops.max(1.0),
            t.analysis_seconds,
            t.numeric_seconds,
            t.solve_seconds,
            t.backward_error
        ));
    }
    s
}
