//! Shared by the kernel benches.

use ancf_core::element::{AncfElement, EnergyModel};
use ancf_core::interpolation::Interpolation;
use ancf_core::term::mirror_upper_blocks;
use criterion::measurement::WallTime;
use criterion::{black_box, BenchmarkGroup};

/// `pointwise/Q` and `pointwise/Q+K`: the element's terms point by point, without the lane
/// batching, for the ratio to `fast/` in the same run.
pub fn bench_pointwise<I: Interpolation, M: EnergyModel<I>>(
    g: &mut BenchmarkGroup<'_, WallTime>,
    el: &AncfElement<I, M>,
    q: &[f64],
) {
    let n = 3 * I::N_SHAPE;
    let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
    g.bench_function("pointwise/Q", |b| {
        b.iter(|| {
            f.fill(0.0);
            el.model().add_force_pointwise(black_box(q), &mut f)
        })
    });
    g.bench_function("pointwise/Q+K", |b| {
        b.iter(|| {
            f.fill(0.0);
            k.fill(0.0);
            let w = el
                .model()
                .add_force_tangent_pointwise(black_box(q), &mut f, &mut k);
            mirror_upper_blocks(&mut k, I::N_SHAPE);
            w
        })
    });
}
