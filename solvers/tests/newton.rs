//! Newton–Raphson with load stepping on mock systems.
mod common;

use ancf_core::system::StaticSystem;
use ancf_solvers::{
    convergence_orders, convergence_ratios, solve_static, ConvergedCheck, NewtonOptions, Progress,
    ProgressEvent, SolveErrorKind, SolveReport, StaticSolution,
};
use common::{LinearSystem, SpringChain, VonMisesTruss};

fn residual_norm(sys: &dyn StaticSystem, u: &[f64], lambda: f64) -> f64 {
    let mut r = vec![0.0; u.len()];
    sys.residual(u, lambda, &mut r).expect("evaluates");
    r.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// A pentadiagonal SPD system (chain with first and second neighbour springs) about a
/// non-zero reference state.
fn band(n: usize) -> LinearSystem {
    let mut t = Vec::new();
    for i in 0..n {
        let k1 = 2.0 + (i as f64).sin();
        t.push((i, i, k1 + 0.01));
        if i + 1 < n {
            t.push((i + 1, i + 1, k1));
            t.push((i, i + 1, -k1));
        }
        if i + 2 < n {
            let k2 = 0.5 + 0.25 * (i as f64).cos();
            t.push((i, i, k2));
            t.push((i + 2, i + 2, k2));
            t.push((i, i + 2, -k2));
        }
    }
    let f = (0..n).map(|i| (0.1 * i as f64).sin()).collect();
    let u0 = (0..n).map(|i| i as f64 * 0.5).collect();
    LinearSystem::from_triplets(n, &t, f, u0)
}

#[test]
fn linear_spd_converges_in_one_iteration() {
    let sys = band(400);
    let sol = solve_static(&sys, &NewtonOptions::default(), None).expect("converges");
    let rep = &sol.report;
    assert_eq!(rep.converged_steps, 1);
    assert_eq!(rep.total_iterations, 1, "{rep:#?}");
    assert_eq!(rep.cutbacks, 0);
    let rel = sol.residual_norm / sys.load_norm();
    assert!(rel < 1e-13, "relative residual {rel:e}");
    assert!((residual_norm(&sys, &sol.unknowns, 1.0) - sol.residual_norm).abs() < 1e-15);
    let step = &rep.steps[0];
    assert_eq!(step.records.len(), 2);
    assert_eq!(step.records[0].line_search_factor, 1.0);
    assert_eq!(step.negative_pivots, Some(0));
    // Symbolic analysis once; one factorization per assembled state.
    assert_eq!(rep.linear.symbolic_analyses, 1);
    assert_eq!(rep.linear.numeric_factorizations, 2);
    println!("relative residual after one iteration: {rel:.3e}");
}

#[test]
fn nonlinear_chain_converges_quadratically() {
    let sys = SpringChain::new(300, true, 1.0, 1.5);
    let sol = solve_static(&sys, &NewtonOptions::default(), None).expect("converges");
    // Exact elongations.
    for i in 0..300 {
        let e = sol.unknowns[i] - if i > 0 { sol.unknowns[i - 1] } else { 0.0 };
        assert!((e - sys.exact_elongation(i, 1.0)).abs() < 1e-9);
    }
    let step = sol.report.steps.last().unwrap();
    let r: Vec<f64> = step.records.iter().map(|r| r.residual_norm).collect();
    let ratios = convergence_ratios(step);
    let orders = convergence_orders(step);
    println!("residuals {r:?}\nratios r_k+1/r_k^2 {ratios:?}\norders {orders:?}");
    // Quadratic: the ratio stays bounded over the asymptotic iterations (those whose
    // next residual is above round-off), and the observed order approaches 2.
    let floor = 1e-10 * r[0];
    let asymptotic: Vec<f64> = step
        .records
        .windows(2)
        .filter(|w| w[1].residual_norm > floor && w[0].residual_norm < 0.1 * r[0])
        .map(|w| w[1].residual_norm / w[0].residual_norm.powi(2))
        .collect();
    assert!(!asymptotic.is_empty());
    assert!(asymptotic.iter().all(|&q| q < 10.0), "{asymptotic:?}");
    assert!(orders.iter().any(|&p| p > 1.8), "{orders:?}");
    assert!(sol.report.linear.numeric_factorizations >= 4);
    assert_eq!(sol.report.linear.symbolic_analyses, 1);
}

#[test]
fn symbolic_analysis_reused_over_many_steps() {
    let sys = SpringChain::new(250, true, 2.0, 3.0);
    let mut opt = NewtonOptions::default();
    opt.stepping.initial_steps = 10;
    opt.stepping.adaptive = false;
    let sol = solve_static(&sys, &opt, None).expect("converges");
    let rep = &sol.report;
    assert_eq!(rep.converged_steps, 10);
    assert_eq!(rep.linear.symbolic_analyses, 1);
    assert_eq!(rep.linear.lu_symbolic_analyses, 0);
    // One linear solve per state (corrections + the converged check per step), each with a
    // factorization of its tangent, with the previous one's held factorization, or (the
    // converged check without a new tangent) with the held factorization alone.
    let held_checks = held_checks(rep);
    assert!(held_checks >= 1);
    assert!(rep.linear.held_checks >= held_checks);
    assert_eq!(
        rep.linear.numeric_factorizations + rep.linear.held_factorization_solves + held_checks,
        rep.total_iterations + rep.converged_steps
    );
    println!(
        "{} steps, {} iterations, {} numeric factorizations, {} symbolic analyses",
        rep.converged_steps,
        rep.total_iterations,
        rep.linear.numeric_factorizations,
        rep.linear.symbolic_analyses
    );
}

/// Iterations that were the converged check with the held factorization, without a new
/// tangent (`NewtonOptions::converged_check`).
fn held_checks(report: &SolveReport) -> usize {
    report
        .steps
        .iter()
        .map(|s| s.records.iter().filter(|r| r.held_check).count())
        .sum()
}

/// Solves `chain` as it is (a tangent claimed to depend on λ) and claiming its dead load.
fn with_and_without_reuse(chain: &SpringChain, opt: &NewtonOptions) -> (StaticSolution, StaticSolution) {
    let mut dead = chain.clone();
    dead.claims_dead_loads = true;
    (
        solve_static(chain, opt, None).expect("converges"),
        solve_static(&dead, opt, None).expect("converges"),
    )
}

/// With a tangent independent of the load factor, each step after the first starts from the
/// factorization of the previous converged state (its last one, at the same state, which the
/// increment test needed anyway): one tangent assembly and one factorization fewer per step,
/// and the same iterates bit for bit, since the reused factor is of the same matrix.
#[test]
fn converged_factorization_is_reused_by_the_next_step() {
    let chain = SpringChain::new(250, true, 2.0, 3.0);
    let mut opt = NewtonOptions::default();
    // Every factorization of the tangent it solves with: the reuse across steps alone, whose
    // iterates are bit-identical (`held_factorization_keeps_the_newton_iterates` below).
    opt.factorization_reuse.enabled = false;
    // The converged check with a new tangent, whose factorization the next step reuses (the
    // check with the held factorization assembles none: then the next step assembles it).
    opt.converged_check = ConvergedCheck::Tangent;
    opt.stepping.initial_steps = 10;
    opt.stepping.adaptive = false;
    let (fresh, reused) = with_and_without_reuse(&chain, &opt);
    let (a, b) = (&fresh.report, &reused.report);
    assert_eq!(
        a.reused_factorizations, 0,
        "the default claims a λ-dependent tangent"
    );
    assert_eq!(b.reused_factorizations, 9, "every step but the first");
    assert_eq!(b.converged_steps, 10);
    assert_eq!(
        b.linear.numeric_factorizations,
        a.linear.numeric_factorizations - 9
    );
    assert_eq!(b.linear.numeric_factorizations, b.total_iterations + 1);
    let iterations = |r: &ancf_solvers::SolveReport| r.steps.iter().map(|s| s.iterations).collect::<Vec<_>>();
    assert_eq!(iterations(a), iterations(b));
    assert_eq!(fresh.unknowns, reused.unknowns);
    for (x, y) in a.steps.iter().zip(&b.steps) {
        assert_eq!(x.negative_pivots, y.negative_pivots);
        let norms =
            |s: &ancf_solvers::StepRecord| s.records.iter().map(|r| r.residual_norm).collect::<Vec<_>>();
        assert_eq!(norms(x), norms(y));
    }
    println!(
        "{} steps, {} iterations: {} factorizations fresh, {} with reuse",
        b.converged_steps,
        b.total_iterations,
        a.linear.numeric_factorizations,
        b.linear.numeric_factorizations
    );
}

/// A failed attempt overwrites the factorization of its starting state, so the retry from
/// that state factorizes afresh: the cut steps reach the same solution as without reuse.
#[test]
fn reuse_survives_step_cutting() {
    // k = c = 1, F = 2 in two steps: the step from λ = 0.5 (e = 0.68) to 1 predicts
    // e = 1.10, beyond e_max = 1.05 (the solution is e* = 1), and is cut.
    let mut chain = SpringChain::new(100, false, 1.0, 2.0);
    chain.e_max = Some(1.05);
    let mut opt = NewtonOptions::default();
    opt.factorization_reuse.enabled = false;
    opt.line_search.enabled = false;
    opt.stepping.initial_steps = 2;
    let (fresh, reused) = with_and_without_reuse(&chain, &opt);
    let (a, b) = (&fresh.report, &reused.report);
    assert!(b.cutbacks >= 1, "{b:#?}");
    assert_eq!(a.cutbacks, b.cutbacks);
    assert_eq!(a.total_iterations, b.total_iterations);
    assert!(b.reused_factorizations >= 1);
    assert_eq!(
        b.linear.numeric_factorizations,
        a.linear.numeric_factorizations - b.reused_factorizations
    );
    assert_eq!(fresh.unknowns, reused.unknowns);
    assert!((reused.unknowns[99] - 100.0).abs() < 1e-6);
    let attempts: Vec<(f64, f64, bool)> = b
        .steps
        .iter()
        .map(|s| (s.start_load_factor, s.load_factor, s.converged))
        .collect();
    // A failed attempt from a converged state (after the first step), retried from it.
    assert!(attempts.iter().any(|a| a.0 > 0.0 && !a.2), "{attempts:?}");
    println!(
        "attempts (from, to, converged) {attempts:?}: {} reused, {} factorizations (fresh {})",
        b.reused_factorizations, b.linear.numeric_factorizations, a.linear.numeric_factorizations
    );
}

#[test]
fn floating_chain_reports_singular_tangent() {
    let mut sys = SpringChain::new(200, true, 1.0, 1.0);
    sys.grounded = false;
    let err = solve_static(&sys, &NewtonOptions::default(), None).unwrap_err();
    assert!(matches!(err.kind, SolveErrorKind::SingularTangent(_)), "{err}");
    let msg = err.to_string();
    assert!(msg.contains("singular"), "{msg}");
    assert_eq!(err.last_converged_load_factor, 0.0);
    assert_eq!(err.last_converged_unknowns, sys.initial_unknowns());
    // Fatal at once: no futile cutting.
    assert_eq!(err.report.steps.len(), 1);
    println!("{msg}");
}

#[test]
fn element_error_is_cured_by_step_cutting() {
    // k = c = 1, F = 2: e* = 1, the linear predictor gives e = 2 > e_max = 1.5.
    let mut sys = SpringChain::new(100, false, 1.0, 2.0);
    sys.e_max = Some(1.5);
    let mut opt = NewtonOptions::default();
    opt.line_search.enabled = false;
    let sol = solve_static(&sys, &opt, None).expect("recovers");
    println!("u_end = {}, residual {:e}", sol.unknowns[99], sol.residual_norm);
    assert!(sol.report.cutbacks >= 1, "{:#?}", sol.report);
    let failed = sol.report.steps.iter().find(|s| !s.converged).unwrap();
    assert!(failed.failure.as_deref().unwrap().contains("elongation"));
    assert!((sol.unknowns[99] - 100.0).abs() < 1e-6);

    // With the line search, the failing trial state is backtracked instead.
    opt.line_search.enabled = true;
    let sol = solve_static(&sys, &opt, None).expect("recovers");
    assert_eq!(sol.report.cutbacks, 0);
    assert!((sol.unknowns[99] - 100.0).abs() < 1e-6);
}

#[test]
fn unreachable_load_gives_clean_error_with_partial_progress() {
    // e_max = 0.9 caps the load at N(0.9) = 1.629 < 2: λ ≤ 0.8145.
    let mut sys = SpringChain::new(100, false, 1.0, 2.0);
    sys.e_max = Some(0.9);
    let lambda_max = (0.9 + 0.729) / 2.0;
    let mut events = 0usize;
    let mut last_converged = 0.0_f64;
    let mut monotone = true;
    let mut obs = |p: &Progress| {
        events += 1;
        if p.event == ProgressEvent::StepConverged {
            monotone &= p.converged_load_factor > last_converged;
            last_converged = p.converged_load_factor;
        }
    };
    let err = solve_static(&sys, &NewtonOptions::default(), Some(&mut obs)).unwrap_err();
    assert!(monotone && events > 0);
    let lam = err.last_converged_load_factor;
    println!(
        "{err}\nsteps {}, cutbacks {}",
        err.report.steps.len(),
        err.report.cutbacks
    );
    assert!(lam <= lambda_max && lam > 0.99 * lambda_max, "λ = {lam}");
    assert_eq!(lam, last_converged);
    assert!(
        matches!(err.kind, SolveErrorKind::StepBelowMinimum { .. }),
        "{err}"
    );
    // The returned state is the converged one at λ.
    assert!(residual_norm(&sys, &err.last_converged_unknowns, lam) < 1e-8);
    let e = err.last_converged_unknowns[0];
    assert!((e - sys.exact_elongation(0, lam)).abs() < 1e-8);
}

#[test]
fn von_mises_truss_below_limit_load() {
    let probe = VonMisesTruss::new(1.0, 0.1, 1.0, 1.0);
    let p = 0.8 * probe.limit_load();
    let sys = VonMisesTruss::new(1.0, 0.1, 1.0, p);
    let sol = solve_static(&sys, &NewtonOptions::default(), None).expect("converges");
    let y = sol.unknowns[1];
    assert!(sol.unknowns[0].abs() < 1e-12);
    assert!(y > 0.1 / 3f64.sqrt() && y < 0.1, "stable branch, y = {y}");
    assert!(((sys.load_at(y) - p) / p).abs() < 1e-7);
    println!(
        "y = {y}, report steps {}, cutbacks {}",
        sol.report.steps.len(),
        sol.report.cutbacks
    );
}

#[test]
fn von_mises_truss_beyond_limit_load() {
    // Under load control there is no nearby equilibrium past the limit point: the solver
    // must either snap through to the inverted branch or stop cleanly at the limit.
    let probe = VonMisesTruss::new(1.0, 0.1, 1.0, 1.0);
    let p = 1.5 * probe.limit_load();
    let sys = VonMisesTruss::new(1.0, 0.1, 1.0, p);
    let mut opt = NewtonOptions::default();
    opt.stepping.initial_steps = 4;
    match solve_static(&sys, &opt, None) {
        Ok(sol) => {
            let y = sol.unknowns[1];
            println!("snapped through: y = {y}");
            assert!(y < -0.1, "inverted branch, y = {y}");
            assert!(((sys.load_at(y) - p) / p).abs() < 1e-7);
        }
        Err(err) => {
            let lam = err.last_converged_load_factor;
            println!("{err}; steps {}", err.report.steps.len());
            assert!(lam <= 1.0 / 1.5 + 1e-9 && lam > 0.5, "λ = {lam}");
            let y = err.last_converged_unknowns[1];
            assert!(((sys.load_at(y) - lam * p) / p).abs() < 1e-7);
        }
    }
}

#[test]
fn options_deserialize_with_defaults_and_reject_unknown_fields() {
    let o: NewtonOptions = serde_json::from_str(
        r#"{"max_iterations": 40, "line_search": {"enabled": false},
            "stepping": {"initial_steps": 5, "min_step": 1e-4},
            "convergence": "residual", "linear": {"method": "lu"}}"#,
    )
    .expect("valid");
    assert_eq!(o.max_iterations, 40);
    assert!(!o.line_search.enabled);
    assert_eq!(o.line_search.max_halvings, 8);
    assert_eq!(o.stepping.initial_steps, 5);
    assert_eq!(o.stepping.growth_factor, 1.5);
    assert_eq!(o.residual_tolerance, NewtonOptions::default().residual_tolerance);
    assert!(serde_json::from_str::<NewtonOptions>(r#"{"max_iteration": 3}"#).is_err());
    assert!(serde_json::from_str::<NewtonOptions>(r#"{"stepping": {"bogus": 1}}"#).is_err());
    let d: NewtonOptions = serde_json::from_str("{}").unwrap();
    assert_eq!(d, NewtonOptions::default());

    // Invalid values are reported, not panicked on.
    let mut bad = NewtonOptions::default();
    bad.stepping.initial_steps = 0;
    let err = solve_static(&band(10), &bad, None).unwrap_err();
    assert!(matches!(err.kind, SolveErrorKind::InvalidInput(_)));
}

#[test]
fn other_criteria_and_methods() {
    use ancf_solvers::{ConvergenceCriterion, LineSearchMethod};
    let sys = SpringChain::new(120, true, 1.0, 2.5);
    for crit in [
        ConvergenceCriterion::Both,
        ConvergenceCriterion::Residual,
        ConvergenceCriterion::Increment,
        ConvergenceCriterion::Either,
    ] {
        for method in [LineSearchMethod::ResidualNorm, LineSearchMethod::Energy] {
            let mut opt = NewtonOptions {
                convergence: crit,
                ..Default::default()
            };
            opt.line_search.enabled = true;
            opt.line_search.method = method;
            let sol = solve_static(&sys, &opt, None).expect("converges");
            let e = sol.unknowns[0];
            assert!(
                (e - sys.exact_elongation(0, 1.0)).abs() < 1e-6,
                "{crit:?} {method:?}"
            );
        }
    }
    // LU only.
    let mut opt = NewtonOptions::default();
    opt.linear.method = ancf_solvers::LinearMethod::Lu;
    let sol = solve_static(&sys, &opt, None).expect("converges");
    assert_eq!(sol.report.linear.symbolic_analyses, 0);
    assert_eq!(sol.report.linear.lu_symbolic_analyses, 1);
    assert!(sol.report.linear.lu_factorizations > 1);
}

#[test]
fn report_timings_and_records_are_consistent() {
    let sys = SpringChain::new(200, true, 1.0, 2.0);
    let mut opt = NewtonOptions::default();
    opt.stepping.initial_steps = 3;
    let mut iterations_seen = 0;
    let mut obs = |p: &Progress| {
        if p.event == ProgressEvent::Iteration {
            iterations_seen += 1;
        }
    };
    let sol = solve_static(&sys, &opt, Some(&mut obs)).expect("converges");
    let rep = &sol.report;
    let records: usize = rep.steps.iter().map(|s| s.records.len()).sum();
    assert_eq!(iterations_seen, records);
    assert!(rep.seconds.total >= rep.seconds.linear);
    for s in &rep.steps {
        for (k, r) in s.records.iter().enumerate() {
            assert_eq!(r.iteration, k);
            assert!(r.residual_norm.is_finite() && r.increment_norm.is_finite());
        }
    }
    assert!((sol.report.steps.last().unwrap().load_factor - 1.0).abs() == 0.0);
}

/// Near convergence a correction is solved with the previous iteration's factorization
/// (`FactorizationReuseOptions`, on by default): each such correction saves a
/// factorization, and the iterates stay Newton's (the exact tangent's corrections to 1e-8):
/// the same iterations in every step, the same residuals down to round-off, and the same
/// solution.
#[test]
fn held_factorization_keeps_the_newton_iterates() {
    let chain = SpringChain::new(300, true, 1.0, 1.5);
    let mut off = NewtonOptions::default();
    off.factorization_reuse.enabled = false;
    off.converged_check = ConvergedCheck::Tangent;
    let on = NewtonOptions::default();
    let a = solve_static(&chain, &off, None).expect("converges");
    let b = solve_static(&chain, &on, None).expect("converges");
    let (ra, rb) = (&a.report, &b.report);
    let held = rb.linear.held_factorization_solves;
    assert!(held >= 1, "{:#?}", rb.linear);
    assert_eq!(ra.linear.held_factorization_solves, 0);
    // Each held-factorization correction saves a factorization, and so does each converged
    // check without a new tangent.
    assert_eq!(
        rb.linear.numeric_factorizations,
        ra.linear.numeric_factorizations - held - held_checks(rb)
    );
    let flagged: usize = rb
        .steps
        .iter()
        .map(|s| s.records.iter().filter(|r| r.held_factorization).count())
        .sum();
    assert_eq!(flagged, held);
    for (x, y) in ra.steps.iter().zip(&rb.steps) {
        assert_eq!(x.iterations, y.iterations);
        for (w, q) in x.records.windows(2).zip(&y.records[1..]) {
            // A correction with relative error δ = 1e-8 changes the next residual by about
            // δ times the previous one (the rest of the next residual is Newton's quadratic
            // term): checked with a margin of 100.
            let d = (w[1].residual_norm - q.residual_norm).abs() / w[0].residual_norm;
            println!(
                "iteration {}: {:.3e} vs {:.3e}, difference / previous residual {d:.1e}",
                q.iteration, w[1].residual_norm, q.residual_norm
            );
            assert!(
                d < 1e-6,
                "iteration {}: {} vs {}",
                q.iteration,
                w[1].residual_norm,
                q.residual_norm
            );
        }
    }
    let scale = a.unknowns.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = a
        .unknowns
        .iter()
        .zip(&b.unknowns)
        .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(diff <= 1e-10 * scale, "{diff:e}");
    for i in 0..300 {
        let e = b.unknowns[i] - if i > 0 { b.unknowns[i - 1] } else { 0.0 };
        assert!((e - chain.exact_elongation(i, 1.0)).abs() < 1e-9);
    }
    println!(
        "{} iterations: {} factorizations without, {} with {} held-factorization corrections",
        rb.total_iterations, ra.linear.numeric_factorizations, rb.linear.numeric_factorizations, held
    );
}

/// The options of the reuse are checked, each naming itself.
#[test]
fn factorization_reuse_options_are_checked() {
    type Edit = fn(&mut NewtonOptions);
    let cases: [(&str, Edit); 4] = [
        ("below_increment", |o| {
            o.factorization_reuse.below_increment = f64::NAN
        }),
        ("relative_error", |o| o.factorization_reuse.relative_error = 1.0),
        ("max_contraction", |o| o.factorization_reuse.max_contraction = 0.0),
        ("max_corrections", |o| o.factorization_reuse.max_corrections = 1),
    ];
    assert!(NewtonOptions::default().validate().is_ok());
    for (name, set) in cases {
        let mut o = NewtonOptions::default();
        set(&mut o);
        let message = o.validate().unwrap_err();
        assert!(message.contains(name), "{name}: {message}");
    }
}

/// The converged check without a new tangent (`NewtonOptions::converged_check`)
/// ends each step at the same iterate as the check with the assembled tangent, so the
/// solution is bit-identical; it only saves that tangent's assembly and solve. Its bound
/// `‖P⁻¹ r‖ / (1 − q)` is the exact-tangent correction of the full check up to the change
/// of the tangent over the last correction. In the single step the check is tried one
/// iteration early too, where the residual test does not hold yet: that iteration is then
/// made in full, and the iterates are still the same.
#[test]
fn converged_check_with_the_held_factorization_returns_the_same_state() {
    let chain = SpringChain::new(300, true, 1.0, 1.5);
    for steps in [1, 4] {
        let mut full = NewtonOptions::default();
        full.stepping.initial_steps = steps;
        full.stepping.adaptive = false;
        full.converged_check = ConvergedCheck::Tangent;
        let mut checked = full.clone();
        checked.converged_check = ConvergedCheck::HeldFactorization;
        let a = solve_static(&chain, &full, None).expect("converges");
        let b = solve_static(&chain, &checked, None).expect("converges");
        assert_eq!(a.unknowns, b.unknowns, "{steps} step(s)");
        assert_eq!(held_checks(&a.report), 0);
        assert_eq!(held_checks(&b.report), steps, "one check per step");
        assert_eq!(b.report.linear.held_checks, steps);
        for (x, y) in a.report.steps.iter().zip(&b.report.steps) {
            assert_eq!(x.iterations, y.iterations);
            assert_eq!(x.negative_pivots, y.negative_pivots);
            let (last_a, last_b) = (x.records.last().unwrap(), y.records.last().unwrap());
            assert!(last_b.held_check && !last_a.held_check);
            assert_eq!(last_a.residual_norm, last_b.residual_norm);
            // The check's bound against the exact-tangent correction of the full check.
            let (exact, bound) = (last_a.relative_increment, last_b.relative_increment);
            println!(
                "{steps} step(s), step {}: correction {exact:.3e}, bound {bound:.3e}",
                x.step
            );
            // The bound holds up to the change of the tangent over the last correction
            // (relative increment at most 0.1 √1e-8 = 1e-5, times the chain's nonlinearity):
            // here within 2e-4 of the exact correction, checked to 1e-2 where the correction
            // is above round-off (1e-12 relative; the single step's is 4e-17, rounding
            // noise); the half tolerance of the check covers a factor 2, so the full check
            // passes whenever it does.
            if exact > 1e-12 {
                assert!((bound / exact - 1.0).abs() < 1e-2, "{bound:e} vs {exact:e}");
            }
            assert!(bound <= 0.5 * full.increment_tolerance);
            assert!(exact <= full.increment_tolerance);
        }
        // The check saves one linear solve with a new tangent per step.
        let solves = |r: &SolveReport| r.linear.numeric_factorizations + r.linear.held_factorization_solves;
        assert_eq!(solves(&a.report), solves(&b.report) + steps);
    }
}
