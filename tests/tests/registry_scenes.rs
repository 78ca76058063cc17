//! Scenes through the registry: the bundled B1 scene gives its centre deflection to the
//! bit of the value before the registry (commit 283f900, `ancf run scenes/ss-plate.toml`),
//! and the new 12- and 16-node shells run from scenes like any declared variant.

use ancf_tests::scenes::{scene_with, solve_scene};

/// B1 (thesis Section 9) as bundled: the registry, the layout mesher and the geometry-map
/// builder reproduce the centre deflection bit for bit (−1.2463965375470777e-3 m at
/// 283f900, printed by `ancf run scenes/ss-plate.toml` into `out/ss-plate/result.json`).
#[test]
fn ss_plate_centre_deflection_is_unchanged_to_the_bit() {
    let r = solve_scene(&scene_with("ss-plate.toml", &[]));
    assert!(r.converged);
    let w = r.points["center"].displacement[2];
    assert_eq!(w.to_bits(), (-0.0012463965375470777f64).to_bits(), "w = {w:e}");
}

