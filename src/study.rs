//! `ancf study`: a sweep over scene parameters, with a table and plots.
//!
//! A study file names a base scene and axes; every combination of axis values is a case,
//! built from the base scene by overriding TOML paths (`element.variant`, `mesh.nx`, ...) or
//! by scaling every load (`scale_loads = true`). Cases run in parallel, each on one thread
//! so their timings are comparable. The study writes `<name>.md` (table, plots, the command
//! that regenerates it), `<name>.csv`, a work-precision plot (error against run time) and a
//! convergence plot (error, or the quantity itself without a reference, against unknowns).

use crate::output::plot::{line_plot_svg, PlotSpec, Series};
use crate::output::table::{fmt_sig, Table};
use crate::run::{prepare_output_dir, solve};
use crate::scene::{line_of, SceneFile};
use ancf_core::system::StaticSystem;
use rayon::prelude::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;
use toml::Value;

/// One or several TOML paths set to the same value.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum Paths {
    One(String),
    Many(Vec<String>),
}

/// A sweep axis.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    pub name: String,
    /// TOML path(s) into the base scene, e.g. `"element.variant"` or `["mesh.nx", "mesh.ny"]`.
    #[serde(default)]
    pub path: Option<Paths>,
    /// Multiply every load of the scene by the value instead.
    #[serde(default)]
    pub scale_loads: bool,
    pub values: Vec<Value>,
    /// How to show each value in tables and plots (default: the value itself).
    #[serde(default)]
    pub labels: Option<Vec<String>>,
}

impl Axis {
    fn label(&self, v: &Value) -> String {
        match &self.labels {
            Some(l) => self
                .values
                .iter()
                .position(|x| x == v)
                .and_then(|i| l.get(i).cloned())
                .unwrap_or_else(|| show(v)),
            None => show(v),
        }
    }
}

/// The quantity of interest: a displacement component of a named point.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quantity {
    pub point: String,
    /// `x`, `y` or `z`.
    pub component: String,
    /// Label for tables and plots.
    #[serde(default)]
    pub label: Option<String>,
}

/// A reference value for the cases whose axis values match `when`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    #[serde(default)]
    pub when: BTreeMap<String, Value>,
    pub value: f64,
    pub source: String,
}

/// A study file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    pub title: String,
    #[serde(default)]
    pub description: Option<String>,
    /// The base scene, relative to the study file.
    pub base: PathBuf,
    /// Output path without extension, relative to the study file (e.g. `../docs/benchmarks/b1`).
    pub output: PathBuf,
    pub quantity: Quantity,
    #[serde(rename = "axis")]
    pub axes: Vec<Axis>,
    /// Axes whose values label the plot lines (default: the first axis).
    #[serde(default)]
    pub series: Option<Vec<String>>,
    /// Abscissa of the second plot: `"unknowns"` (default, a convergence plot on log axes)
    /// or the name of a numeric axis (plotted on a linear axis, e.g. `aspect_ratio`).
    #[serde(default)]
    pub x: Option<String>,
    /// Divide the quantity by its value at the first entry of this axis (others equal).
    #[serde(default)]
    pub normalize: Option<String>,
    #[serde(default, rename = "reference")]
    pub references: Vec<Reference>,
    /// Solve every case this many times and report the fastest (default 1): wall times on
    /// a shared machine jitter, the minimum is the robust estimate of the cost.
    #[serde(default = "one")]
    pub timing_repeats: usize,
}

fn one() -> usize {
    1
}

/// One solved case.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub values: Vec<Value>,
    pub unknowns: usize,
    pub quantity: f64,
    pub converged: bool,
    pub error: Option<String>,
    pub iterations: usize,
    pub steps: usize,
    pub seconds: f64,
}

fn show(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn set_path(root: &mut Value, path: &str, value: Value) -> Result<(), String> {
    let mut cur = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        cur = match cur {
            Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                t.entry(part.to_string())
                    .or_insert_with(|| Value::Table(Default::default()))
            }
            Value::Array(a) => {
                let i: usize = part
                    .parse()
                    .map_err(|_| format!("path {path}: \"{part}\" is not an array index"))?;
                let len = a.len();
                let slot = a
                    .get_mut(i)
                    .ok_or_else(|| format!("path {path}: index {i} out of range ({len})"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            _ => return Err(format!("path {path}: \"{part}\" is not inside a table or array")),
        };
    }
    Ok(())
}

fn scale_loads(root: &mut Value, factor: f64) -> Result<(), String> {
    let loads = match root.get_mut("load") {
        Some(Value::Array(a)) => a,
        _ => return Err("scale_loads: the base scene has no [[load]]".into()),
    };
    for l in loads {
        if let Value::Table(t) = l {
            for key in [
                "force",
                "force_per_length",
                "force_per_area",
                "acceleration",
                "moment",
            ] {
                if let Some(Value::Array(v)) = t.get_mut(key) {
                    for x in v.iter_mut() {
                        let f = x
                            .as_float()
                            .or_else(|| x.as_integer().map(|i| i as f64))
                            .unwrap_or(0.0);
                        *x = Value::Float(f * factor);
                    }
                }
            }
        }
    }
    Ok(())
}

thread_local! {
    /// The single-thread pool of this worker thread (see `run_study_file`).
    static SINGLE: std::cell::RefCell<Option<std::sync::Arc<rayon::ThreadPool>>> =
        const { std::cell::RefCell::new(None) };
}

fn as_f64(v: &Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Run a study file; returns a short summary.
pub fn run_study_file(
    path: &Path,
    out: Option<&Path>,
    force: bool,
    jobs: Option<usize>,
) -> Result<String, String> {
    let source =
        std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let study: Study = toml::from_str(&source).map_err(|e| {
        let line = e.span().map(|s| line_of(&source, s.start)).unwrap_or(0);
        format!("{}:{line}: {}", path.display(), e.message().trim())
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let base_path = dir.join(&study.base);
    let base_source = std::fs::read_to_string(&base_path)
        .map_err(|e| format!("{}: cannot read the base scene: {e}", base_path.display()))?;
    let base: Value =
        toml::from_str(&base_source).map_err(|e| format!("{}: {}", base_path.display(), e.message()))?;
    // Check the base scene itself.
    SceneFile::parse(&base_path, base_source.clone())
        .and_then(|f| f.build().map(|_| ()))
        .map_err(|e| e.to_string())?;
    if study.axes.is_empty() {
        return Err(format!("{}: a study needs at least one [[axis]]", path.display()));
    }
    for a in &study.axes {
        if a.values.is_empty() {
            return Err(format!("{}: axis \"{}\" has no values", path.display(), a.name));
        }
        if a.labels.as_ref().is_some_and(|l| l.len() != a.values.len()) {
            return Err(format!(
                "{}: axis \"{}\" has {} labels for {} values",
                path.display(),
                a.name,
                a.labels.as_ref().map_or(0, |l| l.len()),
                a.values.len()
            ));
        }
        if a.path.is_none() && !a.scale_loads {
            return Err(format!(
                "{}: axis \"{}\" needs a path or scale_loads = true",
                path.display(),
                a.name
            ));
        }
    }
    let out_base = match out {
        Some(o) => o.join(study.output.file_name().unwrap_or_default()),
        None => dir.join(&study.output),
    };
    let out_dir = out_base
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let stem = out_base
        .file_name()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "study".into());
    let files = [
        format!("{stem}.md"),
        format!("{stem}.csv"),
        format!("{stem}-work-precision.svg"),
        format!("{stem}-convergence.svg"),
    ];
    let file_refs: Vec<&str> = files.iter().map(|s| s.as_str()).collect();
    prepare_output_dir(&out_dir, force, &file_refs)?;

    // All combinations, first axis outermost.
    let mut cases: Vec<Vec<Value>> = vec![vec![]];
    for a in &study.axes {
        cases = cases
            .into_iter()
            .flat_map(|c| {
                a.values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push(v.clone());
                    c
                })
            })
            .collect();
    }
    let component = match study.quantity.component.as_str() {
        "x" => 0,
        "y" => 1,
        "z" => 2,
        other => {
            return Err(format!(
                "{}: quantity.component \"{other}\" is not x, y or z",
                path.display()
            ))
        }
    };
    let jobs = jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| e.to_string())?;
    let t_all = Instant::now();
    let results: Vec<Result<CaseResult, String>> = pool.install(|| {
        cases
            .par_iter()
            .map(|values| {
                let mut scene = base.clone();
                for (a, v) in study.axes.iter().zip(values) {
                    if a.scale_loads {
                        let f = as_f64(v).ok_or_else(|| format!("axis {}: {v} is not a number", a.name))?;
                        scale_loads(&mut scene, f)?;
                    }
                    match &a.path {
                        Some(Paths::One(p)) => set_path(&mut scene, p, v.clone())?,
                        Some(Paths::Many(ps)) => {
                            for p in ps {
                                set_path(&mut scene, p, v.clone())?;
                            }
                        }
                        None => {}
                    }
                }
                let text = toml::to_string(&scene).map_err(|e| e.to_string())?;
                let label: Vec<String> = study
                    .axes
                    .iter()
                    .zip(values)
                    .map(|(a, v)| format!("{}={}", a.name, show(v)))
                    .collect();
                let case_path = PathBuf::from(format!("{} [{}]", base_path.display(), label.join(", ")));
                let file = SceneFile::parse(&case_path, text).map_err(|e| e.to_string())?;
                if !matches!(file.scene.analysis.kind.get_ref().as_str(), "static" | "linear") {
                    return Err(format!(
                        "{}: a study sweeps static (or linear) scenes; analysis.kind = \"{}\" runs with `ancf run`",
                        case_path.display(),
                        file.scene.analysis.kind.get_ref()
                    ));
                }
                // One thread per case: timings comparable across cases.
                // One thread per case, timings comparable across cases: every worker of the
                // outer pool keeps one single-thread pool for all its cases (a new pool per
                // case would put each solve on a fresh thread and heap arena, which slowed
                // later cases by up to 3× here).
                SINGLE.with(|cell| {
                    let mut slot = cell.borrow_mut();
                    if slot.is_none() {
                        let pool = rayon::ThreadPoolBuilder::new()
                            .num_threads(1)
                            .build()
                            .map_err(|e| e.to_string())?;
                        *slot = Some(std::sync::Arc::new(pool));
                    }
                    Ok::<(), String>(())
                })?;
                let single = SINGLE.with(|cell| cell.borrow().as_ref().map(std::sync::Arc::clone));
                let single = single.ok_or("no single-thread pool")?;
                single.install(|| {
                    let t = Instant::now();
                    let built = file.build().map_err(|e| e.to_string())?;
                    let build = t.elapsed().as_secs_f64();
                    let (mut res, _) = solve(&file, &built, build, None);
                    for _ in 1..study.timing_repeats.max(1) {
                        let (again, _) = solve(&file, &built, build, None);
                        if again.timings.solve < res.timings.solve {
                            res = again;
                        }
                    }
                    let p = res.points.get(&study.quantity.point).ok_or_else(|| {
                        format!(
                            "quantity.point \"{}\" is not among the scene's output.points",
                            study.quantity.point
                        )
                    })?;
                    Ok(CaseResult {
                        values: values.clone(),
                        unknowns: built.model.n_unknowns(),
                        quantity: p.displacement[component],
                        converged: res.converged,
                        error: res.error.clone(),
                        iterations: res.newton_iterations,
                        steps: res.load_steps,
                        seconds: res.timings.solve + res.timings.build,
                    })
                })
            })
            .collect()
    });
    let results: Vec<CaseResult> = results.into_iter().collect::<Result<_, _>>()?;
    let total = t_all.elapsed().as_secs_f64();
    write_outputs(&study, path, &out_dir, &stem, &results, jobs, total)
}

fn matches(when: &BTreeMap<String, Value>, study: &Study, values: &[Value]) -> bool {
    when.iter().all(|(k, v)| {
        study.axes.iter().position(|a| &a.name == k).is_some_and(|i| {
            let a = &values[i];
            match (as_f64(a), as_f64(v)) {
                (Some(x), Some(y)) => (x - y).abs() <= 1e-12 * y.abs().max(1e-300),
                _ => a == v,
            }
        })
    })
}

fn write_outputs(
    study: &Study,
    study_path: &Path,
    out_dir: &Path,
    stem: &str,
    results: &[CaseResult],
    jobs: usize,
    total: f64,
) -> Result<String, String> {
    let qlabel = study
        .quantity
        .label
        .clone()
        .unwrap_or_else(|| format!("u_{} at {} [m]", study.quantity.component, study.quantity.point));
    // Normalization.
    let norm_axis = match &study.normalize {
        Some(n) => Some(
            study
                .axes
                .iter()
                .position(|a| &a.name == n)
                .ok_or_else(|| format!("normalize = \"{n}\" is not an axis"))?,
        ),
        None => None,
    };
    let normalized: Vec<Option<f64>> = results
        .iter()
        .map(|r| {
            norm_axis.map(|ai| {
                let first = &study.axes[ai].values[0];
                let base = results.iter().find(|o| {
                    o.values
                        .iter()
                        .enumerate()
                        .all(|(k, v)| if k == ai { v == first } else { *v == r.values[k] })
                });
                base.map(|b| r.quantity / b.quantity).unwrap_or(f64::NAN)
            })
        })
        .collect();
    let reference = |r: &CaseResult| {
        study
            .references
            .iter()
            .find(|re| matches(&re.when, study, &r.values))
    };
    let mut headers: Vec<String> = study.axes.iter().map(|a| a.name.clone()).collect();
    headers.extend(["unknowns".into(), qlabel.clone()]);
    if norm_axis.is_some() {
        headers.push("normalized".into());
    }
    headers.extend([
        "reference".into(),
        "rel. error".into(),
        "Newton iterations".into(),
        "load steps".into(),
        "wall time [s]".into(),
        "converged".into(),
    ]);
    let hdr: Vec<&str> = headers.iter().map(|s| s.as_str()).collect();
    let mut table = Table::new(&hdr);
    for (r, nv) in results.iter().zip(&normalized) {
        let mut row: Vec<String> = study
            .axes
            .iter()
            .zip(&r.values)
            .map(|(a, v)| a.label(v))
            .collect();
        row.push(r.unknowns.to_string());
        row.push(fmt_sig(r.quantity, 6));
        if let Some(n) = nv {
            row.push(fmt_sig(*n, 5));
        }
        match reference(r) {
            Some(re) => {
                row.push(fmt_sig(re.value, 6));
                row.push(fmt_sig((r.quantity - re.value).abs() / re.value.abs(), 3));
            }
            None => {
                row.push("—".into());
                row.push("—".into());
            }
        }
        row.push(r.iterations.to_string());
        row.push(r.steps.to_string());
        row.push(fmt_sig(r.seconds, 3));
        row.push(if r.converged {
            "yes".into()
        } else {
            format!("NO: {}", r.error.clone().unwrap_or_default())
        });
        table.push(row);
    }
    // Plot series: the series axes' values; x along the remaining axes in order.
    let series_axes: Vec<usize> = match &study.series {
        Some(names) => names
            .iter()
            .map(|n| {
                study
                    .axes
                    .iter()
                    .position(|a| &a.name == n)
                    .ok_or_else(|| format!("series axis \"{n}\" is not an axis"))
            })
            .collect::<Result<_, _>>()?,
        None => vec![0],
    };
    let key = |r: &CaseResult, with_rest: bool| -> String {
        let mut parts: Vec<String> = series_axes
            .iter()
            .map(|&i| {
                let a = &study.axes[i];
                if i == 0 {
                    a.label(&r.values[i])
                } else {
                    format!("{} = {}", a.name, a.label(&r.values[i]))
                }
            })
            .collect();
        if with_rest {
            for (i, a) in study.axes.iter().enumerate() {
                if !series_axes.contains(&i) && a.name != "mesh" && a.values.len() > 1 && Some(i) != norm_axis
                {
                    parts.push(format!("{} = {}", a.name, a.label(&r.values[i])));
                }
            }
        }
        parts.join(", ")
    };
    let x_axis = match study.x.as_deref() {
        None | Some("unknowns") => None,
        Some(name) => Some(
            study
                .axes
                .iter()
                .position(|a| a.name == name)
                .ok_or_else(|| format!("x = \"{name}\" is neither \"unknowns\" nor an axis"))?,
        ),
    };
    let abscissa = |r: &CaseResult| match x_axis {
        None => r.unknowns as f64,
        Some(i) => as_f64(&r.values[i]).unwrap_or(f64::NAN),
    };
    let mut wp: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let mut conv: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    let any_reference = results.iter().any(|r| reference(r).is_some());
    for (r, nv) in results.iter().zip(&normalized) {
        if !r.converged {
            continue;
        }
        match reference(r) {
            Some(re) => {
                let err = (r.quantity - re.value).abs() / re.value.abs();
                wp.entry(key(r, true)).or_default().push((r.seconds, err));
                conv.entry(key(r, true))
                    .or_default()
                    .push((r.unknowns as f64, err));
            }
            None if !any_reference => {
                let y = nv.unwrap_or(r.quantity.abs());
                conv.entry(key(r, true)).or_default().push((abscissa(r), y));
            }
            None => {}
        }
    }
    let to_series = |m: BTreeMap<String, Vec<(f64, f64)>>| -> Vec<Series> {
        m.into_iter()
            .map(|(label, mut points)| {
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                Series { label, points }
            })
            .collect()
    };
    let wp_file = format!("{stem}-work-precision.svg");
    let conv_file = format!("{stem}-convergence.svg");
    let mut plots: Vec<(String, String)> = Vec::new();
    if any_reference {
        line_plot_svg(
            &out_dir.join(&wp_file),
            &PlotSpec {
                title: &format!("{}: error against run time", study.title),
                x_label: "wall time per case [s]",
                y_label: "relative error",
                log_x: true,
                log_y: true,
            },
            &to_series(wp),
        )?;
        plots.push((
            wp_file.clone(),
            "Work-precision: relative error against wall time (one core per case).".to_string(),
        ));
    }
    let conv_y = if any_reference {
        "relative error".to_string()
    } else if norm_axis.is_some() {
        "normalized quantity".to_string()
    } else {
        format!("|{qlabel}|")
    };
    let x_label = match x_axis {
        None => "unknowns".to_string(),
        Some(i) => study.axes[i].name.clone(),
    };
    line_plot_svg(
        &out_dir.join(&conv_file),
        &PlotSpec {
            title: &format!("{}: {} against {}", study.title, conv_y, x_label),
            x_label: &x_label,
            y_label: &conv_y,
            log_x: x_axis.is_none(),
            log_y: any_reference,
        },
        &to_series(conv),
    )?;
    let caption = if x_axis.is_none() {
        "Convergence against the number of unknowns.".to_string()
    } else {
        format!("{conv_y} against {x_label}.")
    };
    plots.push((conv_file.clone(), caption));
    let mut md = format!("# {}\n\n", study.title);
    if let Some(d) = &study.description {
        md += d.trim();
        md += "\n\n";
    }
    md += &format!(
        "Generated by `ancf study {}` ({} cases, {} in parallel, one thread each, {:.1} s in all; \
         wall time per case is the fastest of {} solves). Regenerate with:\n\n```\ncargo run --release -- \
         study {} --force\n```\n\n",
        study_path.display(),
        results.len(),
        jobs,
        total,
        study.timing_repeats.max(1),
        study_path.display()
    );
    for re in &study.references {
        let when: Vec<String> = re
            .when
            .iter()
            .map(|(k, v)| {
                let shown = study
                    .axes
                    .iter()
                    .find(|a| &a.name == k)
                    .map_or_else(|| show(v), |a| a.label(v));
                format!("{k} = {shown}")
            })
            .collect();
        md += &format!(
            "Reference{}: {} — {}.\n\n",
            if when.is_empty() {
                String::new()
            } else {
                format!(" ({})", when.join(", "))
            },
            fmt_sig(re.value, 6),
            re.source
        );
    }
    for (f, caption) in &plots {
        md += &format!("![{caption}]({f})\n\n");
    }
    md += &table.to_markdown();
    md += "\n";
    std::fs::write(out_dir.join(format!("{stem}.md")), md).map_err(|e| e.to_string())?;
    std::fs::write(out_dir.join(format!("{stem}.csv")), table.to_csv()).map_err(|e| e.to_string())?;
    let failed = results.iter().filter(|r| !r.converged).count();
    Ok(format!(
        "{}: {} cases ({} not converged) in {:.1} s; wrote {}/{stem}.md, .csv and plots\n",
        study.title,
        results.len(),
        failed,
        total,
        out_dir.display()
    ))
}
