//! Energy models composed of terms, without forwarding methods by hand.
//!
//! The energy of an element is a sum of terms, each a density with its own quadrature
//! rule: `W = Σ_t W_t`, so `Q = Σ_t Q_t` and `K = Σ_t K_t` (thesis eq. 17.54 splits the
//! midplane shell energy this way into membrane, shear, thickness and bending parts, each
//! integrated with its own rule). An [`EnergyModel`] of such a sum is built from the
//! generic pieces here, and every method of the trait follows from theirs:
//!
//! * a tuple `(A, B, …)` of models: all of them ([`crate::element`]);
//! * a `Vec<M>` of models of one type: all of them;
//! * an `Option<M>`: the model if present, no energy if absent (an optional remedy term);
//! * an [`Either<A, B>`]: one of two models chosen when the element is built (e.g. one
//!   term when two parts share a rule, two terms otherwise);
//! * a [`Composite`]: a named model (with its own accessors) whose energy is that of the
//!   composition it holds ([`Composite::parts`]).
//!
//! The sums are taken in the order of the parts, so a composition evaluates exactly what
//! the same terms summed one after the other would.
//!
//! ```
//! use ancf_core::compose::{Composite, Either};
//! use ancf_core::element::EnergyModel;
//! # use ancf_core::interpolation::Interpolation;
//! # use ancf_core::scalar::Scalar;
//! # use ancf_core::nalgebra::Vector3;
//! # #[derive(Clone, Debug)]
//! # struct Zero;
//! # impl<I: Interpolation> EnergyModel<I> for Zero {
//! #     fn energy(&self, _: &[f64]) -> f64 { 0.0 }
//! #     fn add_force(&self, _: &[f64], _: &mut [f64]) -> f64 { 0.0 }
//! #     fn add_force_tangent_upper(&self, _: &[f64], _: &mut [f64], _: &mut [f64]) -> f64 { 0.0 }
//! #     fn energy_generic<D: Scalar>(&self, _: &[Vector3<D>]) -> D { D::zero() }
//! #     fn add_force_pointwise(&self, _: &[f64], _: &mut [f64]) -> f64 { 0.0 }
//! #     fn add_force_tangent_pointwise(&self, _: &[f64], _: &mut [f64], _: &mut [f64]) -> f64 { 0.0 }
//! # }
//! # type Membrane = Zero;
//! # type Bending = Zero;
//! # type Remedy = Zero;
//! /// A model with named parts: the energy is that of `terms`, nothing to forward.
//! #[derive(Clone, Debug)]
//! struct MyModel {
//!     terms: (Vec<Membrane>, Option<Remedy>, Either<Bending, (Bending, Bending)>),
//! }
//!
//! impl Composite for MyModel {
//!     type Parts = (Vec<Membrane>, Option<Remedy>, Either<Bending, (Bending, Bending)>);
//!     fn parts(&self) -> &Self::Parts {
//!         &self.terms
//!     }
//! }
//!
//! fn is_model<I: Interpolation, M: EnergyModel<I>>() {}
//! fn check<I: Interpolation>() {
//!     is_model::<I, MyModel>();
//! }
//! ```

use crate::element::EnergyModel;
use crate::interpolation::Interpolation;
use crate::scalar::Scalar;
use crate::stress::{ElementRecovery, RecoveryContext};
use nalgebra::Vector3;
use std::fmt;

/// One of two energy models, chosen when the element is built.
#[derive(Clone, Debug)]
pub enum Either<A, B> {
    /// The first model.
    Left(A),
    /// The second model.
    Right(B),
}

/// A named energy model whose energy is that of the composition it holds: implementing
/// this trait (one associated type, one accessor) makes the type an [`EnergyModel`].
pub trait Composite: Send + Sync + Clone + fmt::Debug + 'static {
    /// The composition: a term, a tuple, `Vec`, `Option` or [`Either`] of models.
    type Parts;
    /// The parts whose energies sum to the model's.
    fn parts(&self) -> &Self::Parts;
    /// Strain and stress recovery of the whole model, when its parts together define the
    /// strains (e.g. an assumed shear strain of one term replacing the compatible one of
    /// another); `None` (the default) leaves it to the first part that supports it.
    fn recover_parts(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        let _ = (ctx, q);
        None
    }
}

/// Every method of [`EnergyModel`] for a collection of models: the sum over the parts
/// `$parts` (an iterator), in order, from zero.
macro_rules! compose_model {
    (
        impl[$($gen:tt)*] for $ty:ty where [$($bound:tt)*];
        |$self_:ident| $parts:expr
    ) => {
        impl<$($gen)*> EnergyModel<I> for $ty where $($bound)* {
            fn energy(&$self_, q: &[f64]) -> f64 {
                $parts.fold(0.0, |w, t| w + t.energy(q))
            }
            fn add_force(&$self_, q: &[f64], f: &mut [f64]) -> f64 {
                $parts.fold(0.0, |w, t| w + t.add_force(q, f))
            }
            fn add_force_tangent_upper(&$self_, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
                $parts.fold(0.0, |w, t| w + t.add_force_tangent_upper(q, f, k))
            }
            fn energy_generic<D: Scalar>(&$self_, q: &[Vector3<D>]) -> D {
                $parts.fold(D::zero(), |w, t| w + t.energy_generic(q))
            }
            fn add_force_pointwise(&$self_, q: &[f64], f: &mut [f64]) -> f64 {
                $parts.fold(0.0, |w, t| w + t.add_force_pointwise(q, f))
            }
            fn add_force_tangent_pointwise(&$self_, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
                $parts.fold(0.0, |w, t| w + t.add_force_tangent_pointwise(q, f, k))
            }
            fn add_discrete_gradient(
                &$self_,
                q0: &[f64],
                q1: &[f64],
                chi: f64,
                f: &mut [f64],
                mut k: Option<&mut [f64]>,
            ) -> Result<f64, String> {
                $parts.try_fold(0.0, |w, t| {
                    Ok(w + t.add_discrete_gradient(q0, q1, chi, f, k.as_deref_mut())?)
                })
            }
            /// The first part that supports recovery.
            fn recover(&$self_, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
                $parts.find_map(|t| t.recover(ctx, q))
            }
        }
    };
}

// A `Vec` of models: all of them, in order.
compose_model! {
    impl[I: Interpolation, M] for Vec<M> where [M: EnergyModel<I>];
    |self| self.iter()
}

// An optional model: absent, it has no energy.
compose_model! {
    impl[I: Interpolation, M] for Option<M> where [M: EnergyModel<I>];
    |self| self.iter()
}

impl<I: Interpolation, A: EnergyModel<I>, B: EnergyModel<I>> EnergyModel<I> for Either<A, B> {
    fn energy(&self, q: &[f64]) -> f64 {
        match self {
            Self::Left(a) => a.energy(q),
            Self::Right(b) => b.energy(q),
        }
    }
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        match self {
            Self::Left(a) => a.add_force(q, f),
            Self::Right(b) => b.add_force(q, f),
        }
    }
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        match self {
            Self::Left(a) => a.add_force_tangent_upper(q, f, k),
            Self::Right(b) => b.add_force_tangent_upper(q, f, k),
        }
    }
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        match self {
            Self::Left(a) => a.energy_generic(q),
            Self::Right(b) => b.energy_generic(q),
        }
    }
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        match self {
            Self::Left(a) => a.add_force_pointwise(q, f),
            Self::Right(b) => b.add_force_pointwise(q, f),
        }
    }
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        match self {
            Self::Left(a) => a.add_force_tangent_pointwise(q, f, k),
            Self::Right(b) => b.add_force_tangent_pointwise(q, f, k),
        }
    }
    fn add_discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        k: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        match self {
            Self::Left(a) => a.add_discrete_gradient(q0, q1, chi, f, k),
            Self::Right(b) => b.add_discrete_gradient(q0, q1, chi, f, k),
        }
    }
    fn recover(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        match self {
            Self::Left(a) => a.recover(ctx, q),
            Self::Right(b) => b.recover(ctx, q),
        }
    }
}

// A named model: the energy of its parts (the one forwarding of the trait's methods).
impl<I: Interpolation, T: Composite> EnergyModel<I> for T
where
    T::Parts: EnergyModel<I>,
{
    fn energy(&self, q: &[f64]) -> f64 {
        self.parts().energy(q)
    }
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        self.parts().add_force(q, f)
    }
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        self.parts().add_force_tangent_upper(q, f, k)
    }
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        self.parts().energy_generic(q)
    }
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        self.parts().add_force_pointwise(q, f)
    }
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        self.parts().add_force_tangent_pointwise(q, f, k)
    }
    fn add_discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        k: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        self.parts().add_discrete_gradient(q0, q1, chi, f, k)
    }
    /// The model's own recovery ([`Composite::recover_parts`]), else that of the first part
    /// that supports it.
    fn recover(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        self.recover_parts(ctx, q)
            .or_else(|| self.parts().recover(ctx, q))
    }
}
