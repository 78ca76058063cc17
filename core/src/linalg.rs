//! Small dense products of the fast path: `a bᵀ`, dot products and `axpy` that vectorize,
//! and the one matrix-product backend (faer) of the dense and GEMM accumulations.

use faer::{Accum, MatMut, MatRef};
use nalgebra::{Matrix3, Vector3};

/// `C = A B` (`Accum::Replace`) or `C += A B` (`Accum::Add`) on one thread: the one dense
/// matrix-product backend of the accumulations (faer's blocked GEMM). The element
/// assembly is already parallel over elements, so the product itself stays sequential.
#[inline]
pub fn matmul(c: MatMut<'_, f64>, accum: Accum, a: MatRef<'_, f64>, b: MatRef<'_, f64>) {
    faer::linalg::matmul::matmul(c, accum, a, b, 1.0, faer::Par::Seq);
}

/// `a bᵀ`.
#[inline(always)]
pub fn outer(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(
        a[0] * b[0],
        a[0] * b[1],
        a[0] * b[2],
        a[1] * b[0],
        a[1] * b[1],
        a[1] * b[2],
        a[2] * b[0],
        a[2] * b[1],
        a[2] * b[2],
    )
}

/// `Σ_k a_k b_k` with four partial sums (vectorizes).
#[inline(always)]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] = fused(x[k], y[k], acc[k]);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ar.iter().zip(br) {
        s += x * y;
    }
    s
}

/// `a b + c`: one fused multiply–add where the target has the instruction (built with
/// `-C target-cpu=native` on any recent x86-64), a multiply and an add otherwise (never
/// the slow software `fma` of the C library).
#[inline(always)]
pub(crate) fn fused(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

/// `y += a x` in blocks of four (the shape-function rows have a constant length, which makes
/// the compiler unroll a plain loop into scalar code instead of vectorizing it).
#[inline(always)]
pub fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    for (yb, xb) in (&mut yc).zip(&mut xc) {
        // whole blocks loaded before the store: vectorizes whether or not the compiler can
        // prove that `x` and `y` do not overlap
        let xv: [f64; 4] = xb.try_into().expect("a block of four");
        let mut yv: [f64; 4] = (&*yb).try_into().expect("a block of four");
        for k in 0..4 {
            yv[k] = fused(a, xv[k], yv[k]);
        }
        yb.copy_from_slice(&yv);
    }
    for (yi, xi) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *yi += a * xi;
    }
}
