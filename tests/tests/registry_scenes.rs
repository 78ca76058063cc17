//! Scenes through the registry: the bundled B1 scene gives its centre deflection to the
//! bit of the value before the registry (commit 283f900, `ancf run scenes/ss-plate.toml`),
//! and the new 12- and 16-node shells run from scenes like any declared variant.

use ancf_tests::scenes::{scene_with, solve_scene};

/// B1 (thesis Section 9) as bundled: the registry, the layout mesher and the geometry-map
/// builder reproduce the centre deflection bit for bit when every element is built on its
/// own and solved by the linear solver of 283f900 (the default one since agrees to 1e-14
/// relative). The bits are those of the lane-batched thin kernel (`ancf_core::lanes::dual`)
/// built for the x86-64-v3 target of `.cargo/config.toml`, whose fused multiply–adds round
/// once: −1.246396537547058e-3 m (the baseline x86-64 build gave −1.2463965375470452e-3 m,
/// 1.0e-14 relative away). They differ from 283f900's −1.2463965375470777e-3 m (printed by
/// `ancf run scenes/ss-plate.toml` into `out/ss-plate/result.json` then) by 1.6e-14
/// relative, the batched kernel's summation order (its energy, forces and tangent move by
/// at most 1.5e-14 relative against the point-by-point path), asserted below 1e-13. Built as `ancf run` builds it, the congruent
/// elements share the first element's integration-point tables
/// (`ancf_core::congruence`), which differ from those each element computed from its own
/// absolute coordinates in the last bits: the deflection then agrees to `1e-12` relative
/// (measured 2.3e-13).
#[test]
fn ss_plate_centre_deflection_is_unchanged_to_the_bit() {
    let file = scene_with("ss-plate.toml", &[]);
    let registry = ancf::elements::registry::Registry::standard();
    let built = file
        .build_sharing(&registry, None, false)
        .expect("the scene builds");
    // With the linear solver of 283f900 (AMD on the scalar pattern, faer's sequential
    // supernodal loop) the pipeline reproduces its value to the bit.
    let mut old_solver = file.clone();
    old_solver.scene.analysis.newton.linear.ordering = ancf::solvers::FillOrdering::ScalarAmd;
    old_solver.scene.analysis.newton.linear.numeric = ancf::solvers::NumericFactorization::Faer;
    let r = ancf::run::solve(&old_solver, &built, 0.0, None).0;
    assert!(r.converged);
    let w = r.points["center"].displacement[2];
    assert_eq!(w.to_bits(), (-0.001246396537547058f64).to_bits(), "w = {w:e}");
    assert!(
        (w / -0.0012463965375470777 - 1.0).abs() <= 1e-13,
        "w = {w:e} against 283f900"
    );
    // The default solver (nested dissection on the node graph, tree-parallel supernodal
    // factorization) eliminates in another order, so its sums round differently: a few
    // units in the last place (3 ulp, 5e-16 relative, when introduced).
    let r = ancf::run::solve(&file, &built, 0.0, None).0;
    assert!(r.converged);
    let wd = r.points["center"].displacement[2];
    assert!(
        (wd / w - 1.0).abs() <= 1e-14,
        "default solver: w = {wd:e}, old solver {w:e}"
    );
    let shared = solve_scene(&file);
    assert!(shared.converged);
    let ws = shared.points["center"].displacement[2];
    assert!(
        (ws / w - 1.0).abs() <= 1e-12,
        "shared: w = {ws:e}, one by one {w:e}"
    );
}

/// The cubic shells on the B5 thin small-deflection cantilever (thesis Table 4; reference
/// Abaqus S8R on 50 × 50, −2.5637e-3 m) on the bundled 8 × 8 mesh with RI ε_m + γ_t:
/// the values printed in `docs/benchmarks/b5-thin-sd.md` (6 digits, so 5e-6 relative)
/// and their distance to S8R (0.114 % and 2.3e-4 %, asserted below 0.15 % and 0.01 %).
/// The point load is a logarithmic singularity, so the S8R value is a value for its mesh,
/// not a converged limit; the documented digits pin the elements themselves.
#[test]
fn cubic_shells_solve_the_thin_cantilever() {
    for (variant, documented, to_s8r) in [("shell12", -0.00256078, 0.0015), ("shell16", -0.00256369, 1e-4)] {
        let file = scene_with(
            "b5-thin-sd.toml",
            &[("variant = \"shell8\"", &format!("variant = \"{variant}\""))],
        );
        let r = solve_scene(&file);
        assert!(r.converged, "{variant}");
        let w = r.points["ne"].displacement[2];
        assert!(
            (w / documented - 1.0).abs() < 5e-6,
            "{variant}: w = {w:e}, documented {documented:e}"
        );
        let err = (w / -2.5637e-3 - 1.0).abs();
        assert!(
            err < to_s8r,
            "{variant}: w = {w:e}, {:.3} % from S8R",
            100.0 * err
        );
    }
}
