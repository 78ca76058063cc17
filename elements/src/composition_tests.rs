//! The compositions of `ancf_core::compose` (tuple, `Vec`, `Option`, `Either`,
//! `Composite`) against the sum of their parts: every method returns the energy
//! `W = Σ_t W_t` and accumulates `Q = Σ_t Q_t`, `K = Σ_t K_t`, whichever path computed it.
use crate::Shell4;
use ancf_core::compose::{Composite, Either};
use ancf_core::element::EnergyModel;
use ancf_core::interpolation::Interpolation;
use ancf_core::nalgebra::Vector3;
use ancf_core::scalar::{c, Scalar};

/// `W = ½ a Σ_i (q_i − q̄_i)²` with a weight `a` per model, so that every composition has a
/// different total and a wrong sum or a dropped part shows.
#[derive(Clone, Debug)]
struct Spring {
    stiffness: f64,
}

impl<I: Interpolation> EnergyModel<I> for Spring {
    fn energy(&self, q: &[f64]) -> f64 {
        0.5 * self.stiffness * q.iter().map(|x| x * x).sum::<f64>()
    }
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        f.iter_mut().zip(q).for_each(|(f, x)| *f += self.stiffness * x);
        <Self as EnergyModel<I>>::energy(self, q)
    }
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        let n = q.len();
        (0..n).for_each(|i| k[i * n + i] += self.stiffness);
        <Self as EnergyModel<I>>::add_force(self, q, f)
    }
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        let mut w = D::zero();
        for v in q {
            w += v.dot(v);
        }
        w * c::<D>(0.5 * self.stiffness)
    }
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        <Self as EnergyModel<I>>::add_force(self, q, f)
    }
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        <Self as EnergyModel<I>>::add_force_tangent_upper(self, q, f, k)
    }
}

/// Every kind of composition at once.
type NamedParts = (Vec<Spring>, Option<Spring>, Either<Spring, (Spring, Spring)>);

#[derive(Clone, Debug)]
struct Named {
    parts: NamedParts,
}

impl Composite for Named {
    type Parts = NamedParts;
    fn parts(&self) -> &Self::Parts {
        &self.parts
    }
}

/// Every method of `model` returns `a · ½|q|²` and accumulates `a q` and `a I`.
fn check<M: EnergyModel<Shell4>>(model: &M, a: f64, label: &str) {
    let n = 3 * Shell4::N_SHAPE;
    let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.7).collect();
    let w = 0.5 * a * q.iter().map(|x| x * x).sum::<f64>();
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-13 * y.abs().max(1.0);
    assert!(close(model.energy(&q), w), "{label}: energy");
    let qv: Vec<Vector3<f64>> = q.chunks(3).map(|v| Vector3::new(v[0], v[1], v[2])).collect();
    assert!(close(model.energy_generic(&qv), w), "{label}: energy_generic");
    type Path<'a, M> = &'a dyn Fn(&M, &[f64], &mut [f64], &mut [f64]) -> f64;
    let paths: [(&str, Path<M>, bool); 4] = [
        ("add_force", &|m, q, f, _| m.add_force(q, f), false),
        (
            "add_force_pointwise",
            &|m, q, f, _| m.add_force_pointwise(q, f),
            false,
        ),
        (
            "add_force_tangent_upper",
            &|m, q, f, k| m.add_force_tangent_upper(q, f, k),
            true,
        ),
        (
            "add_force_tangent_pointwise",
            &|m, q, f, k| m.add_force_tangent_pointwise(q, f, k),
            true,
        ),
    ];
    for (name, path, tangent) in paths {
        let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
        assert!(
            close(path(model, &q, &mut f, &mut k), w),
            "{label}: energy returned by {name}"
        );
        for i in 0..n {
            assert!(close(f[i], a * q[i]), "{label}: {name} force {i}");
            if tangent {
                for j in 0..n {
                    let expected = if i == j { a } else { 0.0 };
                    assert!(
                        close(k[i * n + j], expected),
                        "{label}: {name} tangent ({i}, {j})"
                    );
                }
            }
        }
    }
}

#[test]
fn compositions_sum_their_parts_on_every_path() {
    let s = |stiffness| Spring { stiffness };
    check(&s(1.5), 1.5, "term");
    check(&(s(1.0), s(2.0)), 3.0, "tuple");
    check(&vec![s(1.0), s(2.0), s(4.0)], 7.0, "Vec");
    check(&Some(s(3.0)), 3.0, "Some");
    check(&Option::<Spring>::None, 0.0, "None");
    check(&Either::<Spring, (Spring, Spring)>::Left(s(5.0)), 5.0, "Left");
    check(
        &Either::<Spring, (Spring, Spring)>::Right((s(5.0), s(6.0))),
        11.0,
        "Right",
    );
    let named = |either| Named {
        parts: (vec![s(1.0), s(2.0)], Some(s(4.0)), either),
    };
    check(&named(Either::Left(s(8.0))), 15.0, "Composite (Left)");
    check(
        &named(Either::Right((s(8.0), s(16.0)))),
        31.0,
        "Composite (Right)",
    );
}
