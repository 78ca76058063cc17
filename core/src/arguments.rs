//! The density's arguments at a point and their derivatives over the enhanced parameters.
//!
//! A density is evaluated on its arguments `a = L I + Gᵀ α` (thesis eq. 18.58–18.59 in the
//! density's arguments): the invariants `I` through the density's optional linear map `L`
//! ([`Density::linear_map`]) plus the enhancement `Gᵀ α` of the enhanced parameters `α`
//! ([`Density::enhancement`]). [`arguments`] forms them, [`pull_back`] maps derivatives
//! over the arguments back to the invariants, and [`EnhancedPoint`] / [`EnhancedTotals`]
//! hold the `α` derivatives of one point and of the element (the EAS point of
//! [`crate::eas`]).

use crate::density::Density;
use crate::scalar::Scalar;
use nalgebra::Vector3;

/// Derivatives of a density with respect to its enhanced parameters `α` at one point
/// (see [`Term::density_derivatives_enhanced`](crate::term::Term::density_derivatives_enhanced)).
#[derive(Clone, Debug)]
pub struct EnhancedPoint {
    /// `∂ψ/∂α_j`.
    pub d_alpha: Vec<f64>,
    /// `∂²ψ/∂α_i∂α_j`, row-major `A × A`.
    pub d_aa: Vec<f64>,
    /// `∂²ψ/∂g_c∂α_j` at index `c · A + j`.
    pub d_ga: Vec<Vector3<f64>>,
    /// `∂²ψ/∂I_k∂α_j` over the invariants, row-major `N × A`.
    pub d_ia: Vec<f64>,
    /// Scratch: `ψ'' Gᵀ` over the arguments, row-major `N × A`.
    args_alpha: Vec<f64>,
}

impl EnhancedPoint {
    /// Zeroed derivatives for `n_vec` kinematic vectors and `n_alpha` enhanced parameters.
    pub fn new(n_vec: usize, n_alpha: usize) -> Self {
        Self {
            d_alpha: vec![0.0; n_alpha],
            d_aa: vec![0.0; n_alpha * n_alpha],
            d_ga: vec![Vector3::zeros(); n_vec * n_alpha],
            d_ia: Vec::new(),
            args_alpha: Vec::new(),
        }
    }

    /// The `α` derivatives at a point from `ψ'` over the arguments and the constant blocks
    /// `G ψ'' Gᵀ` (`d_aa`), `Lᵀ ψ'' Gᵀ` (`d_ia`) of a quadratic density
    /// ([`crate::quadratic::Expansion`]).
    pub fn from_constants<const N: usize>(
        &mut self,
        d1a: &[f64; N],
        genh: &[f64],
        d_aa: &[f64],
        d_ia: &[f64],
    ) {
        let na = self.d_alpha.len();
        for j in 0..na {
            self.d_alpha[j] = (0..N).map(|k| genh[j * N + k] * d1a[k]).sum();
        }
        self.d_aa.copy_from_slice(d_aa);
        self.d_ia.clear();
        self.d_ia.extend_from_slice(d_ia);
    }

    /// The `α` derivatives at a point from `ψ'`, `ψ''` over the arguments
    /// `args = L I + Gᵀα` (thesis eq. 18.58–18.59 in the density's arguments):
    /// `∂ψ/∂α = G ψ'`, `∂²ψ/∂α² = G ψ'' Gᵀ` and `∂²ψ/∂I∂α = Lᵀ ψ'' Gᵀ` (into
    /// [`EnhancedPoint::d_ia`]); `d_ga` is left to the caller.
    pub fn from_arguments<const N: usize>(
        &mut self,
        d1a: &[f64; N],
        d2a: &[[f64; N]; N],
        genh: &[f64],
        lmap: Option<&[[f64; N]; N]>,
    ) {
        let na = self.d_alpha.len();
        self.args_alpha.resize(N * na, 0.0);
        self.d_ia.resize(N * na, 0.0);
        let ma = &mut self.args_alpha;
        for r in 0..N {
            for j in 0..na {
                ma[r * na + j] = (0..N).map(|l| d2a[r][l] * genh[j * N + l]).sum();
            }
        }
        for j in 0..na {
            self.d_alpha[j] = (0..N).map(|k| genh[j * N + k] * d1a[k]).sum();
            for i in 0..na {
                self.d_aa[i * na + j] = (0..N).map(|k| genh[i * N + k] * ma[k * na + j]).sum();
            }
        }
        match lmap {
            None => self.d_ia.copy_from_slice(ma),
            Some(l) => {
                for (k, row) in self.d_ia.chunks_exact_mut(na.max(1)).enumerate().take(N) {
                    for (j, x) in row.iter_mut().enumerate() {
                        *x = (0..N).map(|r| l[r][k] * ma[r * na + j]).sum();
                    }
                }
            }
        }
    }
}

/// The density's arguments from the invariants: `L I` (if the density declares a linear
/// map) plus the enhancement `Gᵀ α`.
#[inline]
pub fn arguments<D: Scalar, Den: Density<N>, const N: usize>(
    den: &Den,
    point: &Den::Point,
    inv: [D; N],
    alpha: &[D],
) -> [D; N] {
    let mut args = match den.linear_map(point) {
        None => inv,
        Some(l) => std::array::from_fn(|r| {
            let mut s = D::zero();
            for (c, &lrc) in l[r].iter().enumerate() {
                if lrc != 0.0 {
                    s += inv[c] * lrc;
                }
            }
            s
        }),
    };
    enhance(&mut args, den.enhancement(point), alpha);
    args
}

/// Pull a gradient with respect to the arguments back to the invariants: `Lᵀ d1`.
#[inline]
pub fn pull_back_gradient<const N: usize>(l: &[[f64; N]; N], d1: &[f64; N]) -> [f64; N] {
    let mut g1 = [0.0; N];
    for r in 0..N {
        for c in 0..N {
            g1[c] += l[r][c] * d1[r];
        }
    }
    g1
}

/// Pull derivatives with respect to the arguments back to the invariants: `Lᵀ d1`, `Lᵀ d2 L`.
#[inline]
pub fn pull_back<const N: usize>(
    l: &[[f64; N]; N],
    d1: &[f64; N],
    d2: &[[f64; N]; N],
) -> ([f64; N], [[f64; N]; N]) {
    let mut g1 = [0.0; N];
    let mut m = [[0.0; N]; N]; // d2 L
    for r in 0..N {
        for c in 0..N {
            if l[r][c] != 0.0 {
                g1[c] += l[r][c] * d1[r];
                for k in 0..N {
                    m[k][c] += d2[k][r] * l[r][c];
                }
            }
        }
    }
    let mut g2 = [[0.0; N]; N];
    for r in 0..N {
        for c in 0..N {
            if l[r][c] != 0.0 {
                for k in 0..N {
                    g2[c][k] += l[r][c] * m[r][k];
                }
            }
        }
    }
    (g1, g2)
}

/// Element sums of the enhanced-parameter derivatives (see [`Term::dense_accumulate`](crate::term::Term::dense_accumulate)).
#[derive(Clone, Debug)]
pub struct EnhancedTotals {
    /// `h = ∂W/∂α = Σ_p w ∂ψ/∂α` (length `A`; thesis eq. 18.61).
    pub h: Vec<f64>,
    /// `H = ∂²W/∂α² = Σ_p w ∂²ψ/∂α²`, row-major `A × A` (thesis eq. 18.62).
    pub hh: Vec<f64>,
    /// `Γ = ∂²W/∂q∂α`, row-major `ndof × A` (thesis eq. 18.62).
    pub gamma: Vec<f64>,
}

/// `args_k += Σ_j G[j·N + k] α_j` (thesis eq. 18.58–18.59 in invariant space).
#[inline]
pub fn enhance<D: Scalar>(args: &mut [D], g: &[f64], alpha: &[D]) {
    let n = args.len();
    for (j, &a) in alpha.iter().enumerate() {
        for (k, x) in args.iter_mut().enumerate() {
            let gjk = g[j * n + k];
            if gjk != 0.0 {
                *x += a * gjk;
            }
        }
    }
}
