use ancf_core::interpolation::{Functional, Interpolation};
use ancf_derive::interpolation;

interpolation! {
    /// Doc comments and other outer attributes are forwarded onto the struct.
    pub struct Thin48C1 {
        monomials: tensor(3, 3),
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y, r_xy],
    }
}

interpolation! {
    /// The 48-dof space without the r_xy degrees of freedom.
    pub struct Thin36C1 {
        monomials: tensor(3, 3),
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y, r_xy],
        drop: [r_xy],
    }
}

interpolation! {
    pub struct Thin36C0 {
        monomials: [1, x, y, x^2, x*y, y^2, x^3, x^2*y, x*y^2, y^3, x^3*y, x*y^3],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y],
    }
}

interpolation! {
    pub struct Shell8 {
        monomials: [1, x, y, x^2, x*y, y^2, x^2*y, x*y^2] * [1, z],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0)],
        dofs: [r, r_z],
    }
}

interpolation! {
    pub struct FullyParameterized48 {
        monomials: [1, x, y, x^2, x*y, y^2, x^3, x^2*y, x*y^2, y^3, x^3*y, x*y^3] + z * [1, x, y, x*y],
        nodes: [(-1, -1), (1, -1), (1, 1), (-1, 1)],
        dofs: [r, r_x, r_y, r_z],
    }
}

interpolation! {
    /// Fractional and three-dimensional node coordinates, and a custom name.
    struct Line3 {
        name: "quadratic line",
        monomials: [1, x, x^2],
        nodes: [(-1, 0, 0), (1/2, 0), (1, 0, 0)],
        dofs: [r],
    }
}

/// Apply functional `f` at reference point `p` to shape function `i` of `I`.
fn apply<I: Interpolation>(i: usize, f: Functional, p: [f64; 3]) -> f64 {
    let nm = I::MONOMIALS.len();
    let d = [f.dx, f.dy, f.dz];
    I::MONOMIALS
        .iter()
        .zip(&I::COEFFS[i * nm..(i + 1) * nm])
        .map(|(e, c)| {
            let mut v = *c;
            for k in 0..3 {
                if d[k] > e[k] {
                    return 0.0;
                }
                let falling: u32 = (e[k] - d[k] + 1..=e[k]).map(u32::from).product();
                v *= falling as f64 * p[k].powi(i32::from(e[k] - d[k]));
            }
            v
        })
        .sum()
}

/// Check `φ_j(N_i) = δ_ij` over the emitted dofs, and the consistency of the constants.
fn check<I: Interpolation>() {
    let nm = I::MONOMIALS.len();
    assert_eq!(I::DOFS.len(), I::N_SHAPE);
    assert_eq!(I::COEFFS.len(), I::N_SHAPE * nm);
    assert_eq!(I::COEFFS_EXACT.len(), I::COEFFS.len());
    assert_eq!(I::NODES.len(), I::N_NODES);
    assert_eq!(<I::Shapes as ancf_core::nalgebra::DimName>::DIM, I::N_SHAPE);
    assert_eq!(<I::Dofs as ancf_core::nalgebra::DimName>::DIM, 3 * I::N_SHAPE);
    for (&c, &(n, d)) in I::COEFFS.iter().zip(I::COEFFS_EXACT) {
        assert!(d > 0);
        assert_eq!(c, n as f64 / d as f64);
    }
    for i in 0..I::N_SHAPE {
        for (j, dof) in I::DOFS.iter().enumerate() {
            let v = apply::<I>(i, dof.functional, I::NODES[dof.node]);
            let expected = if i == j { 1.0 } else { 0.0 };
            assert!((v - expected).abs() < 1e-12, "{}: φ_{j}(N_{i}) = {v}", I::NAME);
        }
    }
}

fn main() {
    assert_eq!(Thin48C1::N_SHAPE, 16);
    assert_eq!(Thin36C1::N_SHAPE, 12);
    assert_eq!(Thin36C0::N_SHAPE, 12);
    assert_eq!(Shell8::N_SHAPE, 16);
    assert_eq!(FullyParameterized48::N_SHAPE, 16);
    assert_eq!(Thin48C1::COEFFS.len(), 16 * 16);
    assert_eq!(Thin36C1::COEFFS.len(), 12 * 16);
    assert_eq!(Thin36C0::COEFFS.len(), 12 * 12);
    assert_eq!(Shell8::COEFFS.len(), 16 * 16);
    assert_eq!(FullyParameterized48::COEFFS.len(), 16 * 16);
    assert_eq!(Thin48C1::NAME, "Thin48C1");
    assert_eq!(Line3::NAME, "quadratic line");
    assert_eq!(Line3::NODES[1], [0.5, 0.0, 0.0]);
    assert_eq!(Shell8::MONOMIALS[1], [0, 0, 1]);

    // Partition of unity at ξ = η = 0: the constant coefficients of the position shape
    // functions sum to one.
    let nm = Thin48C1::MONOMIALS.len();
    let const_col = Thin48C1::MONOMIALS.iter().position(|m| *m == [0, 0, 0]).unwrap();
    let sum: f64 = Thin48C1::DOFS
        .iter()
        .enumerate()
        .filter(|(_, d)| d.functional == Functional::new(0, 0, 0))
        .map(|(i, _)| Thin48C1::COEFFS[i * nm + const_col])
        .sum();
    assert!((sum - 1.0).abs() < 1e-15, "sum = {sum}");

    // Dropping keeps the full basis's rows for the remaining dofs.
    let kept = Thin48C1::DOFS
        .iter()
        .enumerate()
        .filter(|(_, d)| d.functional.dx + d.functional.dy < 2);
    for (row, (i, dof)) in kept.enumerate() {
        assert_eq!(Thin36C1::DOFS[row], *dof);
        assert_eq!(
            Thin36C1::COEFFS[row * nm..(row + 1) * nm],
            Thin48C1::COEFFS[i * nm..(i + 1) * nm]
        );
    }

    check::<Thin48C1>();
    check::<Thin36C1>();
    check::<Thin36C0>();
    check::<Shell8>();
    check::<FullyParameterized48>();
    check::<Line3>();
}
