//! Model assembly: parallel element loops give the same bits for any thread count, the
//! sparsity pattern is symmetric and holds every element coupling, and the assembled
//! tangent is the derivative of the assembled residual.

use ancf_core::system::StaticSystem;
use ancf_tests::scenes::scene_with;

fn model() -> ancf::scene::BuiltScene {
    // 600 elements: more than two assembly batches.
    let file = scene_with(
        "ss-plate.toml",
        &[
            ("nx = 16", "nx = 30"),
            ("ny = 16", "ny = 20"),
            ("variant = \"thin48-c1\"", "variant = \"thin36-c0\""),
        ],
    );
    file.build().unwrap()
}

fn assemble(threads: usize, built: &ancf::scene::BuiltScene, u: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let m = &built.model;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut r = vec![0.0; m.n_unknowns()];
        let mut k = vec![0.0; m.pattern().nnz()];
        m.residual_and_tangent(u, 0.7, &mut r, &mut k).unwrap();
        (r, k)
    })
}

/// A deformed state: the reference plus a smooth bump and an in-plane stretch.
fn deformed(built: &ancf::scene::BuiltScene) -> Vec<f64> {
    let mut u = built.model.initial_unknowns();
    for (i, x) in u.iter_mut().enumerate() {
        *x += 1e-3 * ((i as f64) * 0.37).sin();
    }
    u
}

#[test]
fn parallel_assembly_is_bitwise_deterministic() {
    let built = model();
    let u = deformed(&built);
    let (r1, k1) = assemble(1, &built, &u);
    let (r2, k2) = assemble(2, &built, &u);
    let (r3, k3) = assemble(3, &built, &u);
    assert!(
        r1.iter().zip(&r2).all(|(a, b)| a.to_bits() == b.to_bits()),
        "residual differs 1 vs 2 threads"
    );
    assert!(
        k1.iter().zip(&k2).all(|(a, b)| a.to_bits() == b.to_bits()),
        "tangent differs 1 vs 2 threads"
    );
    assert!(r1.iter().zip(&r3).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert!(k1.iter().zip(&k3).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn pattern_is_symmetric_and_tangent_matches_residual() {
    let built = model();
    let m = &built.model;
    let p = m.pattern();
    for i in 0..p.n {
        for &j in &p.col_idx[p.row_ptr[i]..p.row_ptr[i + 1]] {
            assert!(p.find(j, i).is_some(), "pattern lacks ({j}, {i})");
        }
    }
    let u = deformed(&built);
    let (_, k) = assemble(2, &built, &u);
    // Directional derivative of the residual along a random direction vs K·d.
    let d: Vec<f64> = (0..u.len()).map(|i| ((i as f64) * 1.3).cos()).collect();
    let h = 1e-7;
    let shifted = |s: f64| {
        let us: Vec<f64> = u.iter().zip(&d).map(|(a, b)| a + s * b).collect();
        let mut r = vec![0.0; u.len()];
        m.residual(&us, 0.7, &mut r).unwrap();
        r
    };
    let (rp, rm) = (shifted(h), shifted(-h));
    let kd: Vec<f64> = (0..p.n)
        .map(|i| {
            (p.row_ptr[i]..p.row_ptr[i + 1])
                .map(|idx| k[idx] * d[p.col_idx[idx]])
                .sum()
        })
        .collect();
    let fd: Vec<f64> = rp.iter().zip(&rm).map(|(a, b)| (a - b) / (2.0 * h)).collect();
    let err = ancf_tests::rel_max_diff(&fd, &kd, 1e-300);
    assert!(err < 1e-6, "assembled K·d vs finite differences of r: {err:e}");
}
