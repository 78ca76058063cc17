//! Compact forward-mode dual numbers over a few variables, for the fast path.
//!
//! [`Hyper<N>`] carries a value, a gradient `[f64; N]` and a Hessian `[[f64; N]; N]`;
//! [`Grad<N>`] a value and a gradient. Both are plain `Copy` arrays (no `Option`, no
//! allocation) with `#[inline(always)]` arithmetic, so that once a density is inlined the
//! whole dual evaluation is straight-line floating-point code. The Hessian is symmetric:
//! every operation updates only its upper triangle (`j ≥ i`), [`Hyper::hessian`] mirrors it
//! once on extraction (the lower triangle of the stored array is never read or written).
//!
//! Both implement [`num_dual::DualNum`]`<Primitive = f64>` + `Copy`, i.e.
//! [`crate::scalar::Scalar`], so every density written once over generic scalars runs on
//! them unchanged. Every elementary function `f` goes through one chain rule: with
//! `f(x), f'(x), f''(x)` of the real part,
//!
//! ```text
//! value = f,   gradient = f' g,   Hessian = f' H + f'' g gᵀ
//! ```
//!
//! Products and quotients have their own (branch-free) rules.

// Index loops over `0..N` are deliberate: with `N` a constant they unroll completely.
#![allow(clippy::needless_range_loop)]

use num_dual::{DualNum, DualStruct, Mappable};
use num_traits::{FromPrimitive, Inv, Num, One, Signed, Zero};
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign};

/// A first-order dual number over `N` variables: value and gradient.
#[derive(Clone, Copy, Debug)]
pub struct Grad<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub eps: [f64; N],
}

/// A second-order dual number over `N` variables: value, gradient and Hessian.
#[derive(Clone, Copy, Debug)]
pub struct Hyper<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub grad: [f64; N],
    /// Hessian, upper triangle only (`hess[i][j]`, `j ≥ i`); see [`Hyper::hessian`].
    pub hess: [[f64; N]; N],
}

/// `x^e` for a real exponent; integer and half-integer exponents (the common case in
/// energies: `|n|^{-3}`, `J^{-2/2}`...) avoid the general `powf`.
#[inline(always)]
fn pow_real(x: f64, e: f64) -> f64 {
    let e2 = 2.0 * e;
    if e2 == e2.trunc() && e2.abs() <= 64.0 {
        let k = e.floor();
        let p = x.powi(k as i32);
        if k == e {
            p
        } else {
            p * x.sqrt()
        }
    } else {
        x.powf(e)
    }
}

impl<const N: usize> Grad<N> {
    /// A constant (zero gradient).
    #[inline(always)]
    pub const fn constant(re: f64) -> Self {
        Self { re, eps: [0.0; N] }
    }

    /// The `N` independent variables with the given values.
    #[inline(always)]
    pub fn seed(values: [f64; N]) -> [Self; N] {
        let mut x = [Self::constant(0.0); N];
        for k in 0..N {
            x[k].re = values[k];
            x[k].eps[k] = 1.0;
        }
        x
    }

    /// Value.
    #[inline(always)]
    pub fn value(&self) -> f64 {
        self.re
    }

    /// Gradient.
    #[inline(always)]
    pub fn gradient(&self) -> [f64; N] {
        self.eps
    }

    #[inline(always)]
    fn chain2(self, f0: f64, f1: f64, _f2: f64) -> Self {
        let mut r = self;
        r.re = f0;
        for i in 0..N {
            r.eps[i] = f1 * self.eps[i];
        }
        r
    }

    #[inline(always)]
    fn add_(self, o: Self) -> Self {
        let mut r = self;
        r.re += o.re;
        for i in 0..N {
            r.eps[i] += o.eps[i];
        }
        r
    }

    #[inline(always)]
    fn sub_(self, o: Self) -> Self {
        let mut r = self;
        r.re -= o.re;
        for i in 0..N {
            r.eps[i] -= o.eps[i];
        }
        r
    }

    #[inline(always)]
    fn neg_(self) -> Self {
        let mut r = self;
        r.re = -r.re;
        for i in 0..N {
            r.eps[i] = -r.eps[i];
        }
        r
    }

    #[inline(always)]
    fn scale_(self, s: f64) -> Self {
        let mut r = self;
        r.re *= s;
        for i in 0..N {
            r.eps[i] *= s;
        }
        r
    }

    #[inline(always)]
    fn mul_(self, o: Self) -> Self {
        let mut r = self;
        r.re = self.re * o.re;
        for i in 0..N {
            r.eps[i] = self.re * o.eps[i] + o.re * self.eps[i];
        }
        r
    }

    #[inline(always)]
    fn div_(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let q = self.re * inv;
        let mut r = self;
        r.re = q;
        for i in 0..N {
            r.eps[i] = (self.eps[i] - q * o.eps[i]) * inv;
        }
        r
    }
}

impl<const N: usize> Hyper<N> {
    /// A constant (zero gradient and Hessian).
    #[inline(always)]
    pub const fn constant(re: f64) -> Self {
        Self {
            re,
            grad: [0.0; N],
            hess: [[0.0; N]; N],
        }
    }

    /// The `N` independent variables with the given values.
    #[inline(always)]
    pub fn seed(values: [f64; N]) -> [Self; N] {
        let mut x = [Self::constant(0.0); N];
        for k in 0..N {
            x[k].re = values[k];
            x[k].grad[k] = 1.0;
        }
        x
    }

    /// Value.
    #[inline(always)]
    pub fn value(&self) -> f64 {
        self.re
    }

    /// Gradient.
    #[inline(always)]
    pub fn gradient(&self) -> [f64; N] {
        self.grad
    }

    /// The full (symmetric) Hessian, mirrored from the stored upper triangle.
    #[inline(always)]
    pub fn hessian(&self) -> [[f64; N]; N] {
        let mut h = self.hess;
        for i in 0..N {
            for j in 0..i {
                h[i][j] = self.hess[j][i];
            }
        }
        h
    }

    #[inline(always)]
    fn chain2(self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut r = self;
        r.re = f0;
        for i in 0..N {
            r.grad[i] = f1 * self.grad[i];
            let gi = f2 * self.grad[i];
            for j in i..N {
                r.hess[i][j] = f1 * self.hess[i][j] + gi * self.grad[j];
            }
        }
        r
    }

    #[inline(always)]
    fn add_(self, o: Self) -> Self {
        let mut r = self;
        r.re += o.re;
        for i in 0..N {
            r.grad[i] += o.grad[i];
            for j in i..N {
                r.hess[i][j] += o.hess[i][j];
            }
        }
        r
    }

    #[inline(always)]
    fn sub_(self, o: Self) -> Self {
        let mut r = self;
        r.re -= o.re;
        for i in 0..N {
            r.grad[i] -= o.grad[i];
            for j in i..N {
                r.hess[i][j] -= o.hess[i][j];
            }
        }
        r
    }

    #[inline(always)]
    fn neg_(self) -> Self {
        let mut r = self;
        r.re = -r.re;
        for i in 0..N {
            r.grad[i] = -r.grad[i];
            for j in i..N {
                r.hess[i][j] = -r.hess[i][j];
            }
        }
        r
    }

    #[inline(always)]
    fn scale_(self, s: f64) -> Self {
        let mut r = self;
        r.re *= s;
        for i in 0..N {
            r.grad[i] *= s;
            for j in i..N {
                r.hess[i][j] *= s;
            }
        }
        r
    }

    #[inline(always)]
    fn mul_(self, o: Self) -> Self {
        let (a, b) = (self.re, o.re);
        let mut r = self;
        r.re = a * b;
        for i in 0..N {
            r.grad[i] = a * o.grad[i] + b * self.grad[i];
            for j in i..N {
                r.hess[i][j] = a * o.hess[i][j]
                    + b * self.hess[i][j]
                    + self.grad[i] * o.grad[j]
                    + o.grad[i] * self.grad[j];
            }
        }
        r
    }

    /// `q = a/b`: `∇q = (∇a − q∇b)/b`, `Hq = (Ha − q Hb − ∇q∇bᵀ − ∇b∇qᵀ)/b`.
    #[inline(always)]
    fn div_(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let q = self.re * inv;
        let mut gq = [0.0; N];
        for i in 0..N {
            gq[i] = (self.grad[i] - q * o.grad[i]) * inv;
        }
        let mut r = self;
        r.re = q;
        for i in 0..N {
            r.grad[i] = gq[i];
            for j in i..N {
                r.hess[i][j] =
                    (self.hess[i][j] - q * o.hess[i][j] - gq[i] * o.grad[j] - o.grad[i] * gq[j]) * inv;
            }
        }
        r
    }
}

/// Everything shared by [`Grad`] and [`Hyper`]: operators, `num-traits`, [`DualNum`].
macro_rules! impl_common {
    ($T:ident, $nderiv:expr, $field:ident) => {
        impl<const N: usize> Add for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                self.add_(o)
            }
        }
        impl<const N: usize> Sub for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                self.sub_(o)
            }
        }
        impl<const N: usize> Mul for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: Self) -> Self {
                self.mul_(o)
            }
        }
        impl<const N: usize> Div for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: Self) -> Self {
                self.div_(o)
            }
        }
        /// `x mod y = x − y trunc(x/y)`, the truncation being locally constant.
        impl<const N: usize> Rem for $T<N> {
            type Output = Self;
            #[inline(always)]
            #[allow(clippy::suspicious_arithmetic_impl)]
            fn rem(self, o: Self) -> Self {
                self.sub_(o.scale_((self.re / o.re).trunc()))
            }
        }
        impl<const N: usize> Neg for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                self.neg_()
            }
        }
        impl<const N: usize> Neg for &$T<N> {
            type Output = $T<N>;
            #[inline(always)]
            fn neg(self) -> $T<N> {
                self.neg_()
            }
        }

        impl_common!(@refs $T, Add, add, AddAssign, add_assign);
        impl_common!(@refs $T, Sub, sub, SubAssign, sub_assign);
        impl_common!(@refs $T, Mul, mul, MulAssign, mul_assign);
        impl_common!(@refs $T, Div, div, DivAssign, div_assign);
        impl_common!(@refs $T, Rem, rem, RemAssign, rem_assign);

        impl<const N: usize> Add<f64> for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn add(mut self, o: f64) -> Self {
                self.re += o;
                self
            }
        }
        impl<const N: usize> Sub<f64> for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn sub(mut self, o: f64) -> Self {
                self.re -= o;
                self
            }
        }
        impl<const N: usize> Mul<f64> for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: f64) -> Self {
                self.scale_(o)
            }
        }
        impl<const N: usize> Div<f64> for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: f64) -> Self {
                self.scale_(1.0 / o)
            }
        }
        impl<const N: usize> Rem<f64> for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn rem(mut self, o: f64) -> Self {
                self.re %= o;
                self
            }
        }
        impl<const N: usize> AddAssign<f64> for $T<N> {
            #[inline(always)]
            fn add_assign(&mut self, o: f64) {
                self.re += o;
            }
        }
        impl<const N: usize> SubAssign<f64> for $T<N> {
            #[inline(always)]
            fn sub_assign(&mut self, o: f64) {
                self.re -= o;
            }
        }
        impl<const N: usize> MulAssign<f64> for $T<N> {
            #[inline(always)]
            fn mul_assign(&mut self, o: f64) {
                *self = self.scale_(o);
            }
        }
        impl<const N: usize> DivAssign<f64> for $T<N> {
            #[inline(always)]
            fn div_assign(&mut self, o: f64) {
                *self = self.scale_(1.0 / o);
            }
        }
        impl<const N: usize> RemAssign<f64> for $T<N> {
            #[inline(always)]
            fn rem_assign(&mut self, o: f64) {
                self.re %= o;
            }
        }
        impl<const N: usize> Mul<$T<N>> for f64 {
            type Output = $T<N>;
            #[inline(always)]
            fn mul(self, o: $T<N>) -> $T<N> {
                o.scale_(self)
            }
        }
        impl<const N: usize> Add<$T<N>> for f64 {
            type Output = $T<N>;
            #[inline(always)]
            fn add(self, o: $T<N>) -> $T<N> {
                o + self
            }
        }
        impl<const N: usize> Sub<$T<N>> for f64 {
            type Output = $T<N>;
            #[inline(always)]
            #[allow(clippy::suspicious_arithmetic_impl)]
            fn sub(self, o: $T<N>) -> $T<N> {
                o.neg_() + self
            }
        }
        impl<const N: usize> Div<$T<N>> for f64 {
            type Output = $T<N>;
            #[inline(always)]
            fn div(self, o: $T<N>) -> $T<N> {
                o.recip().scale_(self)
            }
        }

        impl<const N: usize> From<f64> for $T<N> {
            #[inline(always)]
            fn from(re: f64) -> Self {
                Self::constant(re)
            }
        }
        impl<const N: usize> Zero for $T<N> {
            #[inline(always)]
            fn zero() -> Self {
                Self::constant(0.0)
            }
            #[inline(always)]
            fn is_zero(&self) -> bool {
                self.re == 0.0
            }
        }
        impl<const N: usize> One for $T<N> {
            #[inline(always)]
            fn one() -> Self {
                Self::constant(1.0)
            }
        }
        impl<const N: usize> Num for $T<N> {
            type FromStrRadixErr = <f64 as Num>::FromStrRadixErr;
            fn from_str_radix(s: &str, radix: u32) -> Result<Self, Self::FromStrRadixErr> {
                f64::from_str_radix(s, radix).map(Self::constant)
            }
        }
        impl<const N: usize> Signed for $T<N> {
            #[inline]
            fn abs(&self) -> Self {
                if self.re.is_sign_negative() {
                    self.neg_()
                } else {
                    *self
                }
            }
            #[inline]
            fn abs_sub(&self, other: &Self) -> Self {
                if self.re > other.re {
                    self.sub_(*other)
                } else {
                    Self::zero()
                }
            }
            #[inline]
            fn signum(&self) -> Self {
                Self::constant(if self.re > 0.0 {
                    1.0
                } else if self.re < 0.0 {
                    -1.0
                } else {
                    0.0
                })
            }
            #[inline]
            fn is_positive(&self) -> bool {
                self.re > 0.0
            }
            #[inline]
            fn is_negative(&self) -> bool {
                self.re < 0.0
            }
        }
        impl<const N: usize> Inv for $T<N> {
            type Output = Self;
            #[inline(always)]
            fn inv(self) -> Self {
                self.recip()
            }
        }
        impl<const N: usize> Sum for $T<N> {
            fn sum<It: Iterator<Item = Self>>(iter: It) -> Self {
                iter.fold(Self::zero(), |a, b| a + b)
            }
        }
        impl<'a, const N: usize> Sum<&'a $T<N>> for $T<N> {
            fn sum<It: Iterator<Item = &'a Self>>(iter: It) -> Self {
                iter.fold(Self::zero(), |a, b| a + *b)
            }
        }
        impl<const N: usize> Product for $T<N> {
            fn product<It: Iterator<Item = Self>>(iter: It) -> Self {
                iter.fold(Self::one(), |a, b| a * b)
            }
        }
        impl<'a, const N: usize> Product<&'a $T<N>> for $T<N> {
            fn product<It: Iterator<Item = &'a Self>>(iter: It) -> Self {
                iter.fold(Self::one(), |a, b| a * *b)
            }
        }
        impl<const N: usize> FromPrimitive for $T<N> {
            fn from_i64(n: i64) -> Option<Self> {
                Some(Self::constant(n as f64))
            }
            fn from_u64(n: u64) -> Option<Self> {
                Some(Self::constant(n as f64))
            }
            fn from_f32(n: f32) -> Option<Self> {
                Some(Self::constant(n as f64))
            }
            fn from_f64(n: f64) -> Option<Self> {
                Some(Self::constant(n))
            }
        }
        /// Comparisons use the value only (the code follows the real-valued path).
        impl<const N: usize> PartialEq for $T<N> {
            #[inline(always)]
            fn eq(&self, other: &Self) -> bool {
                self.re == other.re
            }
        }
        impl<const N: usize> PartialEq<f64> for $T<N> {
            #[inline(always)]
            fn eq(&self, other: &f64) -> bool {
                self.re == *other
            }
        }
        impl<const N: usize> PartialOrd for $T<N> {
            #[inline(always)]
            fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
                self.re.partial_cmp(&other.re)
            }
        }
        impl<const N: usize> PartialOrd<f64> for $T<N> {
            #[inline(always)]
            fn partial_cmp(&self, other: &f64) -> Option<std::cmp::Ordering> {
                self.re.partial_cmp(other)
            }
        }
        impl<const N: usize> fmt::Display for $T<N> {
            fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "{} + {:?}ε", self.re, self.$field)
            }
        }
        impl<const N: usize> DualStruct for $T<N> {
            type Real = f64;
            type Inner = f64;
            #[inline(always)]
            fn re(&self) -> f64 {
                self.re
            }
            #[inline(always)]
            fn from_inner(inner: &f64) -> Self {
                Self::constant(*inner)
            }
        }
        impl<const N: usize> Mappable<Self> for $T<N> {
            type Output<O> = O;
            #[inline(always)]
            fn map_dual<M: Fn(Self) -> O, O>(self, f: M) -> O {
                f(self)
            }
        }

        impl<const N: usize> DualNum for $T<N> {
            type Primitive = f64;
            const NDERIV: usize = $nderiv;
            type InnerDual = f64;

            #[inline(always)]
            fn from_re(re: f64) -> Self {
                Self::constant(re)
            }
            #[inline(always)]
            fn scale(self, factor: &f64) -> Self {
                self.scale_(*factor)
            }
            #[inline(always)]
            fn recip(&self) -> Self {
                let r = 1.0 / self.re;
                let r2 = r * r;
                self.chain2(r, -r2, 2.0 * r2 * r)
            }
            #[inline(always)]
            fn powi(&self, n: i32) -> Self {
                match n {
                    0 => Self::one(),
                    1 => *self,
                    2 => self.mul_(*self),
                    _ => {
                        let x = self.re;
                        let p = x.powi(n - 2);
                        let nf = n as f64;
                        self.chain2(p * x * x, nf * p * x, nf * (nf - 1.0) * p)
                    }
                }
            }
            #[inline(always)]
            fn powf(&self, n: f64) -> Self {
                if n == 0.0 {
                    Self::one()
                } else if n == 1.0 {
                    *self
                } else if n == 2.0 {
                    self.mul_(*self)
                } else {
                    let x = self.re;
                    let p = pow_real(x, n - 2.0);
                    self.chain2(p * x * x, n * p * x, n * (n - 1.0) * p)
                }
            }
            #[inline(always)]
            fn sqrt(&self) -> Self {
                let s = self.re.sqrt();
                let r = 1.0 / self.re;
                let f1 = 0.5 * s * r;
                self.chain2(s, f1, -0.5 * f1 * r)
            }
            #[inline]
            fn cbrt(&self) -> Self {
                let c = self.re.cbrt();
                let r = 1.0 / self.re;
                let f1 = c * r / 3.0;
                self.chain2(c, f1, f1 * r * (1.0 / 3.0 - 1.0))
            }
            #[inline]
            fn exp(&self) -> Self {
                let e = self.re.exp();
                self.chain2(e, e, e)
            }
            #[inline]
            fn exp2(&self) -> Self {
                let l = std::f64::consts::LN_2;
                let e = self.re.exp2();
                self.chain2(e, e * l, e * l * l)
            }
            #[inline]
            fn exp_m1(&self) -> Self {
                let e = self.re.exp();
                self.chain2(self.re.exp_m1(), e, e)
            }
            #[inline]
            fn ln(&self) -> Self {
                let r = 1.0 / self.re;
                self.chain2(self.re.ln(), r, -r * r)
            }
            #[inline]
            fn log(&self, base: f64) -> Self {
                let r = 1.0 / self.re;
                let f1 = r / base.ln();
                self.chain2(self.re.log(base), f1, -f1 * r)
            }
            #[inline]
            fn log2(&self) -> Self {
                let r = 1.0 / self.re;
                let f1 = r / std::f64::consts::LN_2;
                self.chain2(self.re.log2(), f1, -f1 * r)
            }
            #[inline]
            fn log10(&self) -> Self {
                let r = 1.0 / self.re;
                let f1 = r / std::f64::consts::LN_10;
                self.chain2(self.re.log10(), f1, -f1 * r)
            }
            #[inline]
            fn ln_1p(&self) -> Self {
                let r = 1.0 / (1.0 + self.re);
                self.chain2(self.re.ln_1p(), r, -r * r)
            }
            #[inline]
            fn sin(&self) -> Self {
                let (s, c) = self.re.sin_cos();
                self.chain2(s, c, -s)
            }
            #[inline]
            fn cos(&self) -> Self {
                let (s, c) = self.re.sin_cos();
                self.chain2(c, -s, -c)
            }
            #[inline]
            fn tan(&self) -> Self {
                let t = self.re.tan();
                let d = 1.0 + t * t;
                self.chain2(t, d, 2.0 * t * d)
            }
            #[inline]
            fn sin_cos(&self) -> (Self, Self) {
                let (s, c) = self.re.sin_cos();
                (self.chain2(s, c, -s), self.chain2(c, -s, -c))
            }
            #[inline]
            fn asin(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 - x * x);
                let f1 = r.sqrt();
                self.chain2(x.asin(), f1, x * f1 * r)
            }
            #[inline]
            fn acos(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 - x * x);
                let f1 = -r.sqrt();
                self.chain2(x.acos(), f1, x * f1 * r)
            }
            #[inline]
            fn atan(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 + x * x);
                self.chain2(x.atan(), r, -2.0 * x * r * r)
            }
            #[inline]
            fn atan2(&self, other: Self) -> Self {
                let mut a = self.div_(other).atan();
                a.re = self.re.atan2(other.re);
                a
            }
            #[inline]
            fn sinh(&self) -> Self {
                let (s, c) = (self.re.sinh(), self.re.cosh());
                self.chain2(s, c, s)
            }
            #[inline]
            fn cosh(&self) -> Self {
                let (s, c) = (self.re.sinh(), self.re.cosh());
                self.chain2(c, s, c)
            }
            #[inline]
            fn tanh(&self) -> Self {
                let t = self.re.tanh();
                let d = 1.0 - t * t;
                self.chain2(t, d, -2.0 * t * d)
            }
            #[inline]
            fn asinh(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 + x * x);
                let f1 = r.sqrt();
                self.chain2(x.asinh(), f1, -x * f1 * r)
            }
            #[inline]
            fn acosh(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (x * x - 1.0);
                let f1 = r.sqrt();
                self.chain2(x.acosh(), f1, -x * f1 * r)
            }
            #[inline]
            fn atanh(&self) -> Self {
                let x = self.re;
                let r = 1.0 / (1.0 - x * x);
                self.chain2(x.atanh(), r, 2.0 * x * r * r)
            }
            fn sph_j0(&self) -> Self {
                if self.re.abs() < f64::EPSILON {
                    Self::one() - self.mul_(*self) / 6.0
                } else {
                    self.sin() / *self
                }
            }
            fn sph_j1(&self) -> Self {
                if self.re.abs() < f64::EPSILON {
                    *self / 3.0
                } else {
                    let (s, c) = self.sin_cos();
                    (s - *self * c) / (*self * *self)
                }
            }
            fn sph_j2(&self) -> Self {
                if self.re.abs() < f64::EPSILON {
                    *self * *self / 15.0
                } else {
                    let (s, c) = self.sin_cos();
                    let s2 = *self * *self;
                    ((s - *self * c) * 3.0 - s2 * s) / (s2 * *self)
                }
            }
        }
    };
    (@refs $T:ident, $Op:ident, $op:ident, $OpAssign:ident, $op_assign:ident) => {
        impl<'a, const N: usize> $Op<&'a $T<N>> for $T<N> {
            type Output = $T<N>;
            #[inline(always)]
            fn $op(self, o: &'a $T<N>) -> $T<N> {
                $Op::$op(self, *o)
            }
        }
        impl<'a, const N: usize> $Op<$T<N>> for &'a $T<N> {
            type Output = $T<N>;
            #[inline(always)]
            fn $op(self, o: $T<N>) -> $T<N> {
                $Op::$op(*self, o)
            }
        }
        impl<'a, 'b, const N: usize> $Op<&'b $T<N>> for &'a $T<N> {
            type Output = $T<N>;
            #[inline(always)]
            fn $op(self, o: &'b $T<N>) -> $T<N> {
                $Op::$op(*self, *o)
            }
        }
        impl<const N: usize> $OpAssign for $T<N> {
            #[inline(always)]
            fn $op_assign(&mut self, o: $T<N>) {
                *self = $Op::$op(*self, o);
            }
        }
    };
}

impl_common!(Grad, 1, eps);
impl_common!(Hyper, 2, grad);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::Scalar;
    use nalgebra::{Const, U1};
    use num_dual::{Derivative, Dual2SVec64, DualSVec64};

    fn close(a: f64, b: f64, scale: f64) -> bool {
        (a - b).abs() <= 1e-14 * scale.max(1e-300)
    }

    /// Compare `Hyper` with `Dual2SVec64` and `Grad` with `DualSVec64` on a function.
    macro_rules! compare {
        ($name:expr, $n:literal, $x:expr, |$v:ident| $body:expr) => {{
            fn func<D: Scalar>($v: &[D; $n]) -> D {
                $body
            }
            let x: [f64; $n] = $x;
            let h = func(&Hyper::<$n>::seed(x));
            let g = func(&Grad::<$n>::seed(x));
            let xd: [Dual2SVec64<$n>; $n] = std::array::from_fn(|k| {
                Dual2SVec64::new(
                    x[k],
                    Derivative::derivative_generic(U1, Const::<$n>, k),
                    Derivative::none(),
                )
            });
            let r = func(&xd);
            let xg: [DualSVec64<$n>; $n] = std::array::from_fn(|k| {
                DualSVec64::new(x[k], Derivative::derivative_generic(Const::<$n>, U1, k))
            });
            let rg = func(&xg);
            let d1 = r.v1.unwrap_generic(U1, Const::<$n>);
            let d2 = r.v2.unwrap_generic(Const::<$n>, Const::<$n>);
            let e1 = rg.eps.unwrap_generic(Const::<$n>, U1);
            let s0 = r.re.abs();
            let s1 = d1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let s2 = d2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let hh = h.hessian();
            assert!(
                close(h.value(), r.re, s0),
                "{}: value {} vs {}",
                $name,
                h.value(),
                r.re
            );
            assert!(close(g.value(), rg.re, s0), "{}: Grad value", $name);
            for i in 0..$n {
                assert!(
                    close(h.grad[i], d1[i], s1),
                    "{}: grad[{i}] {} vs {}",
                    $name,
                    h.grad[i],
                    d1[i]
                );
                assert!(
                    close(g.eps[i], e1[i], s1),
                    "{}: Grad grad[{i}] {} vs {}",
                    $name,
                    g.eps[i],
                    e1[i]
                );
                for j in 0..$n {
                    assert!(
                        close(hh[i][j], d2[(i, j)], s2),
                        "{}: hess[{i}][{j}] {} vs {}",
                        $name,
                        hh[i][j],
                        d2[(i, j)]
                    );
                }
            }
        }};
    }

    #[test]
    fn smalldual_matches_num_dual() {
        compare!("product-quotient", 3, [0.7, -1.3, 2.1], |v| {
            v[0] * v[1] * v[2] / (v[0] * v[0] + v[2]) - v[1] / v[2] + v[0] * 3.0 - 1.5
        });
        // Unary negation of non-linear terms (value, gradient and Hessian all negated).
        compare!("negation", 3, [0.6, -0.9, 1.4], |v| {
            -(v[0] * v[1] * v[2]) + (-(v[1] * v[2])).exp() * v[0] - (-v[0]).sin()
        });
        compare!("sqrt-powf", 4, [1.2, 0.4, 0.9, 2.5], |v| {
            let n = v[0] * v[1] - v[2] * v[2] * 0.1 + v[3];
            n.powf(-1.5) * v[3] + (v[0] * v[0] + v[1] * v[1]).sqrt() * v[2] + n.powf(0.3) - n.powf(2.0)
        });
        compare!("exp-sin-ln", 5, [0.3, -0.8, 1.1, 0.5, 2.0], |v| {
            (v[0] * v[1]).exp() * v[2].sin() + (v[3] + v[4]).ln() * v[1].cos() - v[4].recip() * v[0]
                + (v[2] * v[3]).tanh()
                + v[0].atan2(v[4])
                + v[3].powi(3) * v[1].powi(-2)
        });
        compare!(
            "kirchhoff-like",
            6,
            [1.05, 0.97, 0.02, 0.013, -0.021, 0.007],
            |v| {
                let n_sq = v[0] * v[1] - v[2] * v[2];
                let f = n_sq.powf(-1.5) * 1.1;
                let e = [(v[0] - 1.0) * 0.5, (v[1] - 1.0) * 0.5, v[2]];
                let k = [v[3] * f - 0.01, v[4] * f + 0.02, v[5] * f];
                let q = |a: [D; 3]| a[0] * a[0] + a[1] * a[1] + a[0] * a[1] * 0.6 + a[2] * a[2] * 0.35;
                q(e) * 2.0 + q(k) * 1e-3
            }
        );
        compare!("misc", 3, [0.4, 0.25, 1.7], |v| {
            v[0].asin()
                + v[1].acos() * v[2].cbrt()
                + v[2].asinh() * v[0].atanh()
                + v[2].acosh()
                + v[0].tan() * v[1].sinh() / v[2].cosh()
                + v[2].exp2() * v[1].log2()
                + v[2].log10()
                + v[0].ln_1p() * v[1].exp_m1()
                + v[2].log(3.0)
                + v[1].sph_j1() * v[2].sph_j2()
                + v[2].sph_j0()
                + (v[0] - v[1]).abs() * v[2]
                + v[0].mul_add(v[1], v[2]) * v[0].powd(v[1])
        });
    }
}
