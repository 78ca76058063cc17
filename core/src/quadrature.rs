//! Quadrature rules on `[-1, 1]` and their tensor products.
//!
//! Gauss–Legendre and Gauss–Lobatto nodes are computed by Newton iteration on the Legendre
//! polynomials (to machine precision, any order), not tabulated. Energy terms carry their
//! own rule, so that e.g. membrane and bending energies, or shear and thickness terms of a
//! shell, can be integrated with different (reduced, selective) rules (thesis Section 18.1).

use serde::{Deserialize, Serialize};

/// A one-dimensional rule on `[-1, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule1d {
    /// The abscissae in `[-1, 1]`.
    pub points: Vec<f64>,
    /// The weights (summing to 2).
    pub weights: Vec<f64>,
}

/// Legendre polynomial `P_n(x)` and its derivative.
fn legendre(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let kf = k as f64;
        let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
        p0 = p1;
        p1 = p2;
    }
    let dp = if (x.abs() - 1.0).abs() < 1e-300 {
        0.5 * (n * (n + 1)) as f64 * x.powi(n as i32 + 1)
    } else {
        n as f64 * (x * p1 - p0) / (x * x - 1.0)
    };
    (p1, dp)
}

/// `n`-point Gauss–Legendre rule, exact for polynomials of degree `2n − 1`.
pub fn gauss_legendre(n: usize) -> Rule1d {
    assert!(n >= 1, "a Gauss rule needs at least one point");
    let mut points = vec![0.0; n];
    let mut weights = vec![0.0; n];
    for i in 0..n {
        // Chebyshev-like initial guess, then Newton.
        let mut x = -(std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(n, x);
            let dx = p / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(n, x);
        points[i] = x;
        weights[i] = 2.0 / ((1.0 - x * x) * dp * dp);
    }
    symmetrize(&mut points, &mut weights);
    Rule1d { points, weights }
}

/// `n`-point Gauss–Lobatto rule (end points included), exact for degree `2n − 3`.
pub fn gauss_lobatto(n: usize) -> Rule1d {
    assert!(n >= 2, "a Lobatto rule needs at least two points");
    let mut points = vec![0.0; n];
    let mut weights = vec![0.0; n];
    let nm1 = n - 1;
    let w_end = 2.0 / (n * nm1) as f64;
    points[0] = -1.0;
    points[nm1] = 1.0;
    weights[0] = w_end;
    weights[nm1] = w_end;
    // Interior points: roots of P'_{n-1}.
    for i in 1..nm1 {
        let mut x = -(std::f64::consts::PI * i as f64 / nm1 as f64).cos();
        for _ in 0..100 {
            // f = P'_{n-1}(x); f' = P''_{n-1}(x) from the Legendre ODE.
            let (p, dp) = legendre(nm1, x);
            let ddp = (2.0 * x * dp - (nm1 * n) as f64 * p) / (1.0 - x * x);
            let dx = dp / ddp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let (p, _) = legendre(nm1, x);
        points[i] = x;
        weights[i] = w_end / (p * p);
    }
    symmetrize(&mut points, &mut weights);
    Rule1d { points, weights }
}

fn symmetrize(points: &mut [f64], weights: &mut [f64]) {
    let n = points.len();
    for i in 0..n / 2 {
        let x = 0.5 * (points[n - 1 - i] - points[i]);
        points[i] = -x;
        points[n - 1 - i] = x;
        let w = 0.5 * (weights[i] + weights[n - 1 - i]);
        weights[i] = w;
        weights[n - 1 - i] = w;
    }
    if n % 2 == 1 {
        points[n / 2] = 0.0;
    }
}

/// The kind of a one-dimensional rule, as written in scene files: `{ gauss = 3 }`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum RuleKind {
    /// `n`-point Gauss–Legendre ([`gauss_legendre`], exact for degree `2n − 1`).
    Gauss(usize),
    /// `n`-point Gauss–Lobatto ([`gauss_lobatto`], end points included, exact for degree
    /// `2n − 3`).
    Lobatto(usize),
}

impl RuleKind {
    /// The one-dimensional rule.
    pub fn rule(&self) -> Rule1d {
        match *self {
            RuleKind::Gauss(n) => gauss_legendre(n),
            RuleKind::Lobatto(n) => gauss_lobatto(n),
        }
    }
    /// Number of points per direction.
    pub fn points(&self) -> usize {
        match *self {
            RuleKind::Gauss(n) | RuleKind::Lobatto(n) => n,
        }
    }
    /// Check the rule is constructible (`gauss ≥ 1`, `lobatto ≥ 2`, at most 20 points).
    pub fn validate(&self) -> Result<(), String> {
        match *self {
            RuleKind::Gauss(n) if (1..=20).contains(&n) => Ok(()),
            RuleKind::Lobatto(n) if (2..=20).contains(&n) => Ok(()),
            RuleKind::Gauss(n) => Err(format!("gauss rule needs 1..=20 points, got {n}")),
            RuleKind::Lobatto(n) => Err(format!("lobatto rule needs 2..=20 points, got {n}")),
        }
    }
}

/// A rule on the reference cell: points `(ξ, η, ζ)` and weights.
#[derive(Clone, Debug, PartialEq)]
pub struct CellRule {
    /// The points `(ξ, η, ζ)`.
    pub points: Vec<[f64; 3]>,
    /// The weights (products of the one-dimensional weights).
    pub weights: Vec<f64>,
}

impl CellRule {
    /// Tensor-product rule on the midplane `ζ = 0` (area integrals).
    pub fn surface(x: &Rule1d, y: &Rule1d) -> Self {
        let mut points = Vec::new();
        let mut weights = Vec::new();
        for (j, &yj) in y.points.iter().enumerate() {
            for (i, &xi) in x.points.iter().enumerate() {
                points.push([xi, yj, 0.0]);
                weights.push(x.weights[i] * y.weights[j]);
            }
        }
        Self { points, weights }
    }

    /// Tensor-product rule through the volume (continuum energies).
    pub fn volume(x: &Rule1d, y: &Rule1d, z: &Rule1d) -> Self {
        let mut points = Vec::new();
        let mut weights = Vec::new();
        for (k, &zk) in z.points.iter().enumerate() {
            for (j, &yj) in y.points.iter().enumerate() {
                for (i, &xi) in x.points.iter().enumerate() {
                    points.push([xi, yj, zk]);
                    weights.push(x.weights[i] * y.weights[j] * z.weights[k]);
                }
            }
        }
        Self { points, weights }
    }

    /// `n × n` Gauss rule on the midplane.
    pub fn gauss_surface(n: usize) -> Self {
        let r = gauss_legendre(n);
        Self::surface(&r, &r)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the rule has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(r: &Rule1d, k: i32) -> f64 {
        r.points.iter().zip(&r.weights).map(|(x, w)| w * x.powi(k)).sum()
    }

    fn exact(k: i32) -> f64 {
        if k % 2 == 1 {
            0.0
        } else {
            2.0 / (k as f64 + 1.0)
        }
    }

    #[test]
    fn gauss_exact_to_degree_2n_minus_1() {
        for n in 1..=12 {
            let r = gauss_legendre(n);
            for k in 0..(2 * n as i32) {
                assert!((integrate(&r, k) - exact(k)).abs() < 1e-14, "n={n} k={k}");
            }
            // and one degree above it has exactly the classical error
            // ∫x^{2n} − Q x^{2n} = 2^{2n+1} (n!)⁴ / ((2n + 1) ((2n)!)²).
            let k = 2 * n as i32;
            let fact = |m: usize| (1..=m).map(|i| i as f64).product::<f64>();
            let expected = 2f64.powi(k + 1) * fact(n).powi(4) / ((k as f64 + 1.0) * fact(2 * n).powi(2));
            let err = exact(k) - integrate(&r, k);
            assert!(
                (err - expected).abs() <= 1e-14 + 1e-10 * expected,
                "n={n}: error {err:e} vs {expected:e}"
            );
        }
    }

    #[test]
    fn lobatto_exact_to_degree_2n_minus_3() {
        for n in 2..=12 {
            let r = gauss_lobatto(n);
            assert_eq!(r.points[0], -1.0);
            assert_eq!(r.points[n - 1], 1.0);
            for k in 0..=(2 * n as i32 - 3) {
                assert!((integrate(&r, k) - exact(k)).abs() < 1e-14, "n={n} k={k}");
            }
        }
    }

    #[test]
    fn known_values() {
        let r = gauss_legendre(2);
        assert!((r.points[1] - 1.0 / 3f64.sqrt()).abs() <= 2.0 * f64::EPSILON);
        let l = gauss_lobatto(3);
        assert_eq!(l.points[1], 0.0);
        assert!((l.weights[1] - 4.0 / 3.0).abs() < 1e-15);
    }
}
