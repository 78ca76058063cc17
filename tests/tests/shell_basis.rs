//! Duality of the shell interpolations (thesis eq. 16.44–16.48): every shape function is
//! one for its own nodal functional and zero for all others, and the position shape
//! functions of the 8-node element are the serendipity functions of eq. 16.48.

use ancf_core::interpolation::{shape_derivatives, Interpolation};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9};

fn dual<I: Interpolation>() {
    let half = [0.7, 0.4, 0.05];
    for (j, dj) in I::DOFS.iter().enumerate() {
        let f = dj.functional;
        let sd = shape_derivatives::<I, f64>(I::NODES[dj.node], half);
        let values = sd.derivative([f.dx, f.dy, f.dz]);
        for (i, v) in values.iter().enumerate() {
            let expect = if i == j { 1.0 } else { 0.0 };
            assert!(
                (v - expect).abs() < 1e-12,
                "{}: shape {i} at functional {j}: {v}",
                I::NAME
            );
        }
    }
}

#[test]
fn shell_interpolations_are_dual_to_their_functionals() {
    dual::<Shell4>();
    dual::<Shell8>();
    dual::<Shell9>();
    dual::<Shell8Q>();
    assert_eq!(
        [
            Shell4::N_SHAPE,
            Shell8::N_SHAPE,
            Shell9::N_SHAPE,
            Shell8Q::N_SHAPE
        ]
        .map(|n| 3 * n),
        [24, 48, 54, 72]
    );
}

#[test]
fn shell8_positions_use_the_serendipity_functions() {
    let n = |xi: f64, eta: f64| -> [f64; 8] {
        [
            -0.25 * (xi - 1.0) * (eta - 1.0) * (eta + xi + 1.0),
            0.25 * (xi + 1.0) * (eta - 1.0) * (eta - xi + 1.0),
            0.25 * (xi + 1.0) * (eta + 1.0) * (eta + xi - 1.0),
            -0.25 * (xi - 1.0) * (eta + 1.0) * (eta - xi - 1.0),
            0.5 * (xi - 1.0) * (xi + 1.0) * (eta - 1.0),
            -0.5 * (eta - 1.0) * (eta + 1.0) * (xi + 1.0),
            -0.5 * (xi - 1.0) * (xi + 1.0) * (eta + 1.0),
            0.5 * (eta - 1.0) * (eta + 1.0) * (xi - 1.0),
        ]
    };
    for (xi, eta, z) in [(0.3, -0.6, 0.0), (-0.8, 0.1, 0.4), (0.55, 0.95, -0.7)] {
        let sd = shape_derivatives::<Shell8, f64>([xi, eta, z], [0.5, 0.5, 0.05]);
        let expect = n(xi, eta);
        for (node, e) in expect.iter().enumerate() {
            // Node-major: shape 2·node is r, 2·node + 1 is r_z (scaled by z = ζ h/2).
            assert!((sd.n[2 * node] - e).abs() < 1e-14);
            assert!((sd.n[2 * node + 1] - z * 0.05 * e).abs() < 1e-14);
        }
    }
}
