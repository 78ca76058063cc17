//! Static benchmarks B1 and B2 of the thesis (`../shared/references/thesis-benchmarks.md`)
//! solved end to end: scene file → model → Newton with exact tangents.

use ancf_solvers::convergence_ratios;
use ancf_tests::scenes::{scene_with, solve_scene};

/// Navier series for the simply supported square plate under a centre load (linear
/// Kirchhoff theory): w = α F a² / D, α = 0.0116008 for ν = 0.3.
fn navier(force: f64) -> f64 {
    let (e, h, nu, a) = (1e7, 0.01, 0.3, 1.0);
    let d = e * h * h * h / (12.0 * (1.0 - nu * nu));
    0.0116008 * force * a * a / d
}

fn b1_linear(variant: &str, n: usize) -> f64 {
    let nx = format!("nx = {n}");
    let ny = format!("ny = {n}");
    let v = format!("variant = \"{variant}\"");
    let file = scene_with(
        "ss-plate.toml",
        &[
            ("nx = 16", &nx),
            ("ny = 16", &ny),
            ("variant = \"thin48-c1\"", &v),
            ("force = [0.0, 0.0, -0.1]", "force = [0.0, 0.0, -1e-4]"),
        ],
    );
    let r = solve_scene(&file);
    assert!(r.converged, "{variant} {n}×{n}: {:?}", r.error);
    let w = -r.points["center"].displacement[2];
    (w - navier(1e-4)).abs() / navier(1e-4)
}

#[test]
fn b1_linear_limit_matches_navier_and_converges() {
    // 48 C1 on 16 × 16 within 0.5 % of the Navier value (F = 1e-4 N, w/h ≈ 1e-4).
    let e48 = b1_linear("thin48-c1", 16);
    assert!(e48 < 0.005, "48 C1 16×16: error {e48:.4e}");
    // The error falls with refinement for all three elements.
    for variant in ["thin48-c1", "thin36-c1", "thin36-c0"] {
        let errors: Vec<f64> = [2, 4, 8, 16].iter().map(|&n| b1_linear(variant, n)).collect();
        for w in errors.windows(2) {
            assert!(
                w[1] < w[0],
                "{variant}: error does not fall with refinement: {errors:?}"
            );
        }
    }
}

#[test]
fn b1_newton_converges_quadratically_in_one_step() {
    // F = 10 N, membrane dominated (w/h ≈ 2.4), one load step from the flat plate.
    let file = scene_with(
        "ss-plate.toml",
        &[
            ("nx = 16", "nx = 8"),
            ("ny = 16", "ny = 8"),
            ("force = [0.0, 0.0, -0.1]", "force = [0.0, 0.0, -10.0]"),
        ],
    );
    let r = solve_scene(&file);
    assert!(r.converged, "{:?}", r.error);
    assert_eq!(r.load_steps, 1, "a single load step suffices with exact tangents");
    assert_eq!(r.newton.cutbacks, 0);
    let step = r.newton.steps.iter().find(|s| s.converged).unwrap();
    let residuals: Vec<f64> = step.records.iter().map(|it| it.residual_norm).collect();
    let ratios = convergence_ratios(step);
    // In the last iterations before round-off (residuals above 1e-8 of the initial one),
    // r_{k+1} / r_k² stays bounded (quadratic convergence): the last three such ratios lie
    // within a factor 10 of each other.
    let r0 = residuals[0];
    let pre_round_off: Vec<f64> = ratios
        .iter()
        .zip(residuals.windows(2))
        .filter(|(_, w)| w[1] > 1e-8 * r0)
        .map(|(q, _)| *q)
        .collect();
    assert!(
        pre_round_off.len() >= 3,
        "too few iterations to judge: {residuals:?}"
    );
    let tail = &pre_round_off[pre_round_off.len() - 3..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(
        lo > 0.0 && hi <= 10.0 * lo,
        "ratios r_k+1/r_k² {ratios:?} (residuals {residuals:?})"
    );
    // and the convergence accelerates: each reduction factor is much smaller than the last.
    let n = residuals.len();
    let (f1, f2) = (
        residuals[n - 1] / residuals[n - 2],
        residuals[n - 2] / residuals[n - 3],
    );
    assert!(f1 < 0.1 * f2, "not quadratic: {residuals:?}");
}

#[test]
fn b2_48c1_converges_at_aspect_ratio_21() {
    // The thesis's finite-difference tangent failed here (Section 10).
    for n in ["2", "4", "6"] {
        let nx = format!("nx = {n}");
        let ny = format!("ny = {n}");
        let file = scene_with(
            "cantilever-irregular.toml",
            &[
                ("aspect_ratio = 3.0", "aspect_ratio = 21.0"),
                ("nx = 4", &nx),
                ("ny = 4", &ny),
            ],
        );
        let r = solve_scene(&file);
        assert!(r.converged, "48 C1, AR 21, {n}×{n}: {:?}", r.error);
        assert!(r.points["ne"].displacement[2] < 0.0);
    }
}
