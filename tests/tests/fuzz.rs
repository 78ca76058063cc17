//! Bounded mutation fuzzing of scene files (issue 11, done-when 6): the bundled scenes,
//! shrunk to 1–2 elements a side, mutated by a seeded generator (lines deleted, duplicated,
//! swapped or truncated; numbers perturbed to zero, negative, huge, tiny, NaN, ∞ or
//! fractional; keys exchanged between lines; values changed to another type) and taken
//! through parse and the full check (`SceneFile::build_limited` with a small memory limit,
//! then `preflight`), with a tiny solve every few cases. Every case must end without a
//! panic; every error must name a line or a field; every solved result must be finite.
//!
//! CI runs `ANCF_FUZZ_CASES` cases (default 10 000, about ten seconds in release); a longer run:
//! `ANCF_FUZZ_CASES=100000 cargo test --release -p ancf-tests --test fuzz -- --nocapture`
//! (prints the counts). `ANCF_FUZZ_SEED` changes the seed.

use ancf::run::{preflight, solve};
use ancf::scene::SceneFile;
use ancf_elements::registry::Registry;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// SplitMix64: a small seeded generator, so that every failure can be replayed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// The bundled scenes with every mesh count reduced to at most 2.
fn base_scenes() -> Vec<(PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut out = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("scenes/")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "toml") && !p.to_string_lossy().ends_with(".study.toml")
        })
        .collect();
    entries.sort();
    for path in entries {
        let text = std::fs::read_to_string(&path).expect("scene");
        let shrunk: Vec<String> = text
            .lines()
            .map(|l| {
                let t = l.trim_start();
                if t.starts_with("nx =") || t.starts_with("ny =") {
                    let key = &t[..2];
                    format!("{key} = 2")
                } else {
                    l.to_string()
                }
            })
            .collect();
        out.push((path, shrunk.join("\n") + "\n"));
    }
    assert!(out.len() >= 5, "bundled scenes found: {}", out.len());
    out
}

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "0.5",
    "4.0",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "4096",
    "5000",
    "1000000000",
    "-0.0",
    "3",
    "1e-9",
    "\"x\"",
    "[]",
    "[1.0, 2.0]",
    "true",
    "{}",
];

/// One mutation of `text`.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    if lines.is_empty() {
        return String::new();
    }
    let i = rng.below(lines.len());
    match rng.below(8) {
        0 => {
            lines.remove(i);
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(i, l);
        }
        2 | 3 => {
            // A number (or, with no number on the line, the whole value) replaced.
            let l = &lines[i];
            let value = NUMBERS[rng.below(NUMBERS.len())];
            let replaced = match l.find(|c: char| c.is_ascii_digit() || c == '-') {
                Some(start) if l.contains('=') && start > l.find('=').unwrap_or(0) => {
                    let end = l[start..]
                        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-' || c == '+'))
                        .map_or(l.len(), |e| start + e);
                    format!("{}{}{}", &l[..start], value, &l[end..])
                }
                _ => match l.split_once('=') {
                    Some((k, _)) => format!("{k}= {value}"),
                    None => l.clone(),
                },
            };
            lines[i] = replaced;
        }
        4 => {
            // Keys exchanged between two lines.
            let j = rng.below(lines.len());
            if let (Some((ki, vi)), Some((kj, vj))) = (lines[i].split_once('='), lines[j].split_once('=')) {
                let (a, b) = (format!("{kj}={vi}"), format!("{ki}={vj}"));
                lines[i] = a;
                lines[j] = b;
            }
        }
        5 => {
            let j = rng.below(lines.len());
            lines.swap(i, j);
        }
        6 => {
            // Truncated at a byte of line i.
            let l = &lines[i];
            let cut = rng.below(l.len() + 1);
            let cut = (0..=cut).rev().find(|&c| l.is_char_boundary(c)).unwrap_or(0);
            lines[i] = l[..cut].to_string();
            lines.truncate(i + 1);
        }
        _ => {
            // A value's type changed: string ↔ number ↔ array.
            if let Some((k, v)) = lines[i].split_once('=') {
                let v = v.trim();
                let new = if v.starts_with('"') {
                    "7".to_string()
                } else if v.starts_with('[') {
                    "\"r\"".to_string()
                } else {
                    format!("[{v}]")
                };
                lines[i] = format!("{k}= {new}");
            }
        }
    }
    lines.join("\n") + "\n"
}

/// Whether a scene error names a line or a field the user can find.
fn names_a_place(e: &ancf::scene::SceneError) -> bool {
    const FIELDS: &[&str] = &[
        "geometry", "mesh", "element", "material", "support", "load", "analysis", "output", "title", "field",
        "variant", "table", "key",
    ];
    e.line.is_some() || FIELDS.iter().any(|f| e.message.contains(f))
}

#[derive(Default, Debug)]
struct Counts {
    cases: usize,
    parse_errors: usize,
    check_errors: usize,
    preflight_errors: usize,
    accepted: usize,
    solved: usize,
    solve_failed: usize,
}

#[test]
fn mutated_scenes_never_panic_and_errors_name_a_place() {
    let cases: usize = std::env::var("ANCF_FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000);
    let seed: u64 = std::env::var("ANCF_FUZZ_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(11);
    let scenes = base_scenes();
    let registry = Registry::standard();
    let mut rng = Rng(seed);
    let mut counts = Counts::default();
    let mut problems: Vec<String> = Vec::new();
    // Panics are caught and reported with the scene; keep the default hook quiet.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    for case in 0..cases {
        let (path, base) = &scenes[rng.below(scenes.len())];
        let mut text = base.clone();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        counts.cases += 1;
        let outcome = catch_unwind(AssertUnwindSafe(|| -> Result<(), String> {
            let file = match SceneFile::parse(path, text.clone()) {
                Ok(f) => f,
                Err(e) => {
                    counts.parse_errors += 1;
                    return if names_a_place(&e) && !e.message.is_empty() {
                        Ok(())
                    } else {
                        Err(format!("parse error naming no line or field: {e}"))
                    };
                }
            };
            let built = match file.build_limited(&registry, Some(16 << 20)) {
                Ok(b) => b,
                Err(e) => {
                    counts.check_errors += 1;
                    return if names_a_place(&e) && !e.message.is_empty() {
                        Ok(())
                    } else {
                        Err(format!("check error naming no line or field: {e}"))
                    };
                }
            };
            if let Err(m) = preflight(&built) {
                counts.preflight_errors += 1;
                return if m.is_empty() {
                    Err("empty preflight message".into())
                } else {
                    Ok(())
                };
            }
            counts.accepted += 1;
            let newton = &file.scene.analysis.newton;
            let cheap = built.model.n_elements() <= 4
                && newton.max_iterations <= 100
                && newton.stepping.max_steps <= 2000;
            if case % 8 == 0 && cheap {
                let (r, q) = solve(&file, &built, 0.0, None);
                counts.solved += 1;
                if !r.converged {
                    counts.solve_failed += 1;
                    if !matches!(r.error.as_deref(), Some(m) if !m.is_empty()) {
                        return Err("a failed solve without a message".into());
                    }
                }
                let finite = q.iter().all(|x| x.is_finite())
                    && r.points
                        .values()
                        .all(|p| p.displacement.iter().all(|x| x.is_finite()))
                    && r.reaction_force.iter().all(|x| x.is_finite());
                if !finite {
                    return Err(format!("non-finite output (status {:?})", r.status));
                }
            }
            Ok(())
        }));
        let problem = match outcome {
            Ok(Ok(())) => None,
            Ok(Err(m)) => Some(m),
            Err(p) => Some(format!(
                "panic: {}",
                p.downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default()
            )),
        };
        if let Some(m) = problem {
            problems.push(format!(
                "case {case} (seed {seed}, from {}): {m}\n---\n{text}---",
                path.display()
            ));
            if problems.len() >= 5 {
                break;
            }
        }
    }
    std::panic::set_hook(hook);
    println!("fuzz: {counts:?}");
    assert!(
        problems.is_empty(),
        "{} problem(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
    // The run exercised every stage.
    assert!(
        counts.parse_errors > 0 && counts.check_errors > 0 && counts.accepted > 0,
        "{counts:?}"
    );
}
