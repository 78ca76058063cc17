//! The generated bases of the three thin elements: duality, reproduction of linear fields,
//! the 36 C1 / 48 C1 relation, and inter-element continuity (thesis Section 8).

use ancf_core::geometry::{nodal_coordinates, Geometry};
use ancf_core::interpolation::{shape_derivatives, Interpolation};
use ancf_core::nalgebra::{Matrix3, Vector3};
use ancf_core::scalar::Scalar;
use ancf_elements::{Thin36C0, Thin36C1, Thin48C1};

const HALF: [f64; 3] = [0.37, 0.61, 0.005];

/// `functional_j(N_i) = δ_ij` for the physical shape functions, to 1e-14.
fn duality<I: Interpolation>() {
    for (j, dj) in I::DOFS.iter().enumerate() {
        let node = I::NODES[dj.node];
        let sd = shape_derivatives::<I, f64>(node, HALF);
        let f = dj.functional;
        let values = sd.derivative([f.dx, f.dy, f.dz]);
        for (i, v) in values.iter().enumerate() {
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!(
                (v - expected).abs() < 1e-14,
                "{}: functional {} of dof {j} applied to N_{i} = {v}",
                I::NAME,
                f.name()
            );
        }
    }
}

#[test]
fn bases_are_dual_to_their_functionals() {
    duality::<Thin48C1>();
    duality::<Thin36C1>();
    duality::<Thin36C0>();
}

/// An affine map `r = a + B ξ` (any linear field of the physical coordinates).
struct Affine {
    a: Vector3<f64>,
    b: Matrix3<f64>,
}

impl Geometry for Affine {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let mut r = self.a.map(D::from);
        for (i, ri) in r.iter_mut().enumerate() {
            for (k, xk) in xi.iter().enumerate() {
                *ri += *xk * self.b[(i, k)];
            }
        }
        r
    }
}

fn reproduces_linear_fields<I: Interpolation>() {
    let map = Affine {
        a: Vector3::new(0.3, -1.1, 2.0),
        b: Matrix3::new(0.9, 0.2, 0.0, -0.3, 1.4, 0.0, 0.25, -0.15, 0.0),
    };
    let q = nodal_coordinates::<I, _>(&map, HALF);
    for &xi in &[
        [-0.3, 0.7, 0.0],
        [0.91, -0.55, 0.0],
        [0.0, 0.0, 0.0],
        [-1.0, 0.2, 0.0],
    ] {
        let sd = shape_derivatives::<I, f64>(xi, HALF);
        let mut r = Vector3::zeros();
        let mut rx = Vector3::zeros();
        let mut rxx = Vector3::zeros();
        for i in 0..I::N_SHAPE {
            let qi = Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]);
            r += qi * sd.n[i];
            rx += qi * sd.n_x[i];
            rxx += qi * sd.n_xx[i];
        }
        let exact = map.point(xi);
        assert!(
            (r - exact).norm() < 1e-14 * (1.0 + exact.norm()),
            "{} at {xi:?}",
            I::NAME
        );
        let exact_rx = map.b.column(0) / HALF[0];
        assert!((rx - exact_rx).norm() < 1e-13, "{} slope at {xi:?}", I::NAME);
        assert!(rxx.norm() < 1e-12, "{} curvature of a linear field", I::NAME);
    }
}

#[test]
fn linear_fields_are_reproduced_exactly() {
    reproduces_linear_fields::<Thin48C1>();
    reproduces_linear_fields::<Thin36C1>();
    reproduces_linear_fields::<Thin36C0>();
}

#[test]
fn thin36_c1_is_thin48_c1_with_zero_twist() {
    // Every 36 C1 shape function equals the 48 C1 shape function of the same dof, so the
    // interpolated fields agree for any q36 and q48 = q36 with r_xy = 0.
    for &xi in &[[-0.3, 0.7, 0.0], [0.91, -0.55, 0.0], [0.1, 0.2, 0.0]] {
        let a = shape_derivatives::<Thin36C1, f64>(xi, HALF);
        let b = shape_derivatives::<Thin48C1, f64>(xi, HALF);
        let mut k = 0;
        for (i, dof) in Thin48C1::DOFS.iter().enumerate() {
            if dof.functional.dx == 1 && dof.functional.dy == 1 {
                continue;
            }
            for d in [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [0, 2, 0], [1, 1, 0]] {
                assert_eq!(
                    a.derivative(d)[k],
                    b.derivative(d)[i],
                    "shape {i} derivative {d:?}"
                );
            }
            k += 1;
        }
        assert_eq!(k, Thin36C1::N_SHAPE);
    }
}

/// Shape functions (and derivative `d`) of `I` along the south edge `η = −1`.
fn along_south<I: Interpolation>(t: f64, d: [u8; 3]) -> Vec<f64> {
    shape_derivatives::<I, f64>([t, -1.0, 0.0], HALF)
        .derivative(d)
        .to_vec()
}

#[test]
fn c0_edge_displacement_is_cubic_and_determined_by_the_edge_nodes() {
    // Nodes 0 and 1 lie on the south edge. The edge field depends on their dofs only ...
    for t in [-0.8, -0.25, 0.4, 0.95] {
        let n = along_south::<Thin36C0>(t, [0, 0, 0]);
        for (i, dof) in Thin36C0::DOFS.iter().enumerate() {
            if dof.node >= 2 {
                assert!(
                    n[i].abs() < 1e-15,
                    "shape {i} of node {} is {} on the edge",
                    dof.node,
                    n[i]
                );
            }
        }
    }
    // ... and is a cubic in t: the fourth finite difference of every shape function vanishes.
    for i in 0..Thin36C0::N_SHAPE {
        let f = |t: f64| along_south::<Thin36C0>(t, [0, 0, 0])[i];
        let h = 0.3;
        let d4 = f(-0.6) - 4.0 * f(-0.6 + h) + 6.0 * f(-0.6 + 2.0 * h) - 4.0 * f(-0.6 + 3.0 * h)
            + f(-0.6 + 4.0 * h);
        assert!(
            d4.abs() < 1e-14,
            "shape {i} is not cubic along the edge: Δ⁴ = {d4}"
        );
    }
    // The normal slope along the edge is not determined by the edge nodes: C0, not C1.
    let ny = along_south::<Thin36C0>(0.3, [0, 1, 0]);
    let off_edge = Thin36C0::DOFS
        .iter()
        .enumerate()
        .filter(|(_, d)| d.node >= 2)
        .map(|(i, _)| ny[i].abs())
        .fold(0.0, f64::max);
    assert!(
        off_edge > 1e-3,
        "the C0 element's normal slope should depend on off-edge nodes"
    );
}

/// Two elements side by side share the east/west edge; for random shared nodal values the
/// position and both slopes agree along the edge for the C1 elements.
fn c1_continuity<I: Interpolation>() {
    // Element A east edge (ξ = 1) has nodes 1, 2; element B west edge (ξ = −1) nodes 0, 3.
    let shared = [(1usize, 0usize), (2, 3)];
    let dofs_per_node = I::N_SHAPE / I::N_NODES;
    let mut state = 0x2545F4914F6CDD1Du64;
    let mut rnd = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state as f64 / u64::MAX as f64) * 2.0 - 1.0
    };
    let mut qa: Vec<f64> = (0..3 * I::N_SHAPE).map(|_| rnd()).collect();
    let mut qb: Vec<f64> = (0..3 * I::N_SHAPE).map(|_| rnd()).collect();
    for (na, nb) in shared {
        for k in 0..3 * dofs_per_node {
            qb[3 * dofs_per_node * nb + k] = qa[3 * dofs_per_node * na + k];
        }
    }
    let _ = &mut qa;
    for t in [-0.9, -0.3, 0.2, 0.77] {
        for d in [[0, 0, 0], [1, 0, 0], [0, 1, 0]] {
            let sa = shape_derivatives::<I, f64>([1.0, t, 0.0], HALF);
            let sb = shape_derivatives::<I, f64>([-1.0, t, 0.0], HALF);
            let field = |s: &[f64], q: &[f64]| {
                let mut r = Vector3::zeros();
                for i in 0..I::N_SHAPE {
                    r += Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]) * s[i];
                }
                r
            };
            let ra = field(sa.derivative(d), &qa);
            let rb = field(sb.derivative(d), &qb);
            assert!(
                (ra - rb).norm() < 1e-13,
                "{}: derivative {d:?} jumps across the edge at t = {t}",
                I::NAME
            );
        }
    }
}

#[test]
fn c1_elements_have_continuous_edge_slopes() {
    c1_continuity::<Thin48C1>();
    c1_continuity::<Thin36C1>();
}
