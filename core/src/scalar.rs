//! Scalars: `f64` and the forward-mode dual numbers of `num-dual`.
//!
//! Every shape function, strain measure and energy density in `ancf` is written once,
//! generic over [`Scalar`], so that the same code yields values (`f64`), gradients
//! ([`num_dual::DualSVec64`]) and Hessians ([`num_dual::Dual2SVec64`]).

pub use num_dual::DualNum;

/// The scalar bound used throughout: a (possibly dual) number over `f64`.
///
/// This is `num_dual::DualNum<Primitive = f64> + Copy` (num-dual 0.15).
pub trait Scalar: DualNum<Primitive = f64> + Copy {}

impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Lift an `f64` constant into the scalar type.
#[inline(always)]
pub fn c<T: Scalar>(x: f64) -> T {
    T::from(x)
}
