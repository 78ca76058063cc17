//! Bit-identical results at any thread count (issue 11, done-when 7). The 32 × 32 version
//! of `scenes/ss-plate-64.toml` is the smallest of the bundled plates that differed in the
//! last bits between 1 and 2 threads (4e-14 relative, from the first linear solve on): faer
//! split its dense kernels by the thread count. The factorization is now split for a fixed
//! degree (`FACTORIZATION_PARALLELISM`), and element results are scattered over row ranges, each in element order.

use ancf::run::solve;
use ancf_tests::scenes::scene_with;

#[test]
fn ss_plate_32_is_bit_identical_at_1_2_and_3_threads() {
    let file = scene_with(
        "ss-plate-64.toml",
        &[("nx = 64", "nx = 32"), ("ny = 64", "ny = 32")],
    );
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    let solve_on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| solve(&file, &built, 0.0, None))
    };
    let (r1, q1) = solve_on(1);
    // Two threads, and three (the scatter splits the rows into as many parts as there are
    // threads, and three parts cut the rows at places two do not).
    for threads in [2, 3] {
        let (r2, q2) = solve_on(threads);
        compare(&r1, &q1, &r2, &q2, threads);
    }
}

fn compare(r1: &ancf::run::RunResult, q1: &[f64], r2: &ancf::run::RunResult, q2: &[f64], threads: usize) {
    assert!(r1.converged && r2.converged, "{:?} {:?}", r1.error, r2.error);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let differing = q1
        .iter()
        .zip(q2)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    assert_eq!(
        differing,
        0,
        "{threads} threads: {differing} of {} coordinates differ",
        q1.len()
    );
    assert_eq!(bits(q1), bits(q2));
    // Every reported number of the iterations too.
    let history = |r: &ancf::run::RunResult| -> Vec<u64> {
        r.newton
            .steps
            .iter()
            .flat_map(|s| &s.records)
            .flat_map(|i| {
                [
                    i.residual_norm,
                    i.increment_norm,
                    i.relative_residual,
                    i.relative_increment,
                ]
            })
            .chain([r.elastic_energy, r.external_work])
            .chain(r.reaction_force)
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(
        history(r1),
        history(r2),
        "{threads} threads: reported numbers differ"
    );
    assert_eq!(r1.newton_iterations, r2.newton_iterations);
}
