//! The tree-parallel supernodal factorization and solve (`ancf_solvers::supernodal`)
//! against faer's sequential ones, and bit-identical at any thread count, for every
//! fill-reducing ordering.
mod common;

use ancf_solvers::{
    FillOrdering, LinearSolverOptions, NumericFactorization, SparseSymmetricSolver, SupernodalMode,
};
use common::LinearSystem;

/// `K = L ⊗ S + c I` on an `m × m` grid of nodes with 3 unknowns each: `L` the graph
/// Laplacian of the 8-neighbour grid with positive weights, `S` a fixed SPD 3 × 3 block, so
/// `K` is SPD and the unknowns of a node form one block (identical rows), as in an ANCF
/// tangent.
fn block_grid(m: usize) -> LinearSystem {
    let s = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 2.0]];
    block_grid_with(m, &s.iter().map(|r| r.to_vec()).collect::<Vec<_>>())
}

/// [`block_grid`] with the node block `s` (SPD, `b × b`: `b` unknowns per node).
fn block_grid_with(m: usize, s: &[Vec<f64>]) -> LinearSystem {
    let mut t = Vec::new();
    grid_triplets(m, s, 0, &mut t);
    system(s.len() * m * m, t)
}

/// The entries of [`block_grid_with`]'s `K` without the diagonal shift, its unknowns
/// numbered from `offset`.
fn grid_triplets(m: usize, s: &[Vec<f64>], offset: usize, t: &mut Vec<(usize, usize, f64)>) {
    let b = s.len();
    let mut w = 0.0_f64;
    let node = |x: usize, y: usize| offset / b + y * m + x;
    for y in 0..m {
        for x in 0..m {
            for (dx, dy) in [(1i64, 0i64), (0, 1), (1, 1), (-1, 1)] {
                let (xx, yy) = (x as i64 + dx, y as i64 + dy);
                if xx < 0 || xx >= m as i64 || yy >= m as i64 {
                    continue;
                }
                let (na, nb) = (node(x, y), node(xx as usize, yy as usize));
                w += 0.61;
                let k = 1.0 + 0.5 * w.sin();
                for (i, row) in s.iter().enumerate() {
                    for (j, &sij) in row.iter().enumerate() {
                        if j >= i {
                            t.push((b * na + i, b * na + j, k * sij));
                            t.push((b * nb + i, b * nb + j, k * sij));
                        }
                        t.push((b * na + i, b * nb + j, -k * sij));
                    }
                }
            }
        }
    }
}

/// `K = (the entries t) + 10⁻³ I`, `f_i = cos(0.3 i)`.
fn system(n: usize, mut t: Vec<(usize, usize, f64)>) -> LinearSystem {
    for p in 0..n {
        t.push((p, p, 1e-3));
    }
    // (`from_triplets` adds an off-diagonal entry to both triangles: the diagonal blocks
    // are entered by their upper triangles.)
    let f = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
    LinearSystem::from_triplets(n, &t, f, vec![0.0; n])
}

/// The solution, the number of negative pivots and the largest supernode's columns.
fn solve_with_statistics(
    sys: &LinearSystem,
    options: &LinearSolverOptions,
    threads: usize,
) -> (Vec<f64>, usize, usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut s = SparseSymmetricSolver::new(&sys.pattern, options.clone()).unwrap();
        assert!(s.is_supernodal());
        assert_eq!(
            s.has_tree_parallel_factorization(),
            options.numeric == NumericFactorization::TreeParallel,
            "{options:?}"
        );
        s.factorize(&sys.values).unwrap();
        let mut x = vec![0.0; sys.pattern.n];
        s.solve(&sys.f, &mut x).unwrap();
        // The solve itself is accurate: no refinement step has to rescue it.
        assert_eq!(s.stats().refinement_steps, 0, "{options:?}");
        let largest = s.factor_statistics().map_or(0, |f| f.largest_supernode);
        (x, s.negative_pivots().unwrap(), largest)
    })
}

/// The number of entries whose bits differ.
fn differing_bits(a: &[f64], b: &[f64]) -> usize {
    a.iter()
        .zip(b)
        .filter(|(x, y)| x.to_bits() != y.to_bits())
        .count()
}

/// Solves `sys` on the tree-parallel path at 1, 2 and 3 threads and on faer's, with
/// `ordering`: the tree-parallel solutions are bit-identical and all factors positive
/// definite; faer's factor is the same up to the order of the sums, so the solutions agree
/// to round-off of the conditioning (K's condition number here is about 1e5). Returns the
/// largest supernode's columns.
fn assert_bit_identical_and_equal_to_faer(sys: &LinearSystem, ordering: FillOrdering) -> usize {
    let options = |numeric| LinearSolverOptions {
        ordering,
        numeric,
        supernodal: SupernodalMode::Always,
        ..Default::default()
    };
    let tree = options(NumericFactorization::TreeParallel);
    let (x1, neg1, largest) = solve_with_statistics(sys, &tree, 1);
    assert_eq!(neg1, 0, "{ordering:?}");
    for threads in [2, 3] {
        let (x, neg, _) = solve_with_statistics(sys, &tree, threads);
        assert_eq!(neg, neg1, "{ordering:?}");
        let differing = differing_bits(&x1, &x);
        assert_eq!(
            differing, 0,
            "{ordering:?}: {differing} entries differ at {threads} threads"
        );
    }
    let (xf, negf, _) = solve_with_statistics(sys, &options(NumericFactorization::Faer), 1);
    assert_eq!(negf, 0, "{ordering:?}");
    let scale = xf.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let diff = x1.iter().zip(&xf).fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(diff <= 1e-9 * scale, "{ordering:?}: {diff:e} of {scale:e}");
    largest
}

#[test]
fn tree_parallel_agrees_with_faer_and_is_bit_identical_across_threads() {
    let sys = block_grid(48);
    for ordering in FillOrdering::ALL {
        assert_bit_identical_and_equal_to_faer(&sys, ordering);
    }
}

/// With 9 unknowns per node (as the thin 36-dof plate) the first separator of a 48 × 48 grid
/// is one supernode of over 400 columns, whose updates are applied in parallel over chunks
/// of its columns: still bit-identical at 1, 2 and 3 threads and equal to faer's factor up
/// to the order of the sums.
#[test]
fn large_separators_updated_in_chunks_stay_bit_identical() {
    let b = 9;
    let block: Vec<Vec<f64>> = (0..b)
        .map(|i| {
            (0..b)
                .map(|j| {
                    if i == j {
                        4.0
                    } else {
                        0.4 * ((i + 2 * j) as f64).cos() / b as f64
                    }
                })
                .collect()
        })
        .collect();
    // Symmetric: S_ij from the pair (min, max).
    let block: Vec<Vec<f64>> = (0..b)
        .map(|i| (0..b).map(|j| block[i.min(j)][i.max(j)]).collect())
        .collect();
    let sys = block_grid_with(48, &block);
    let largest = assert_bit_identical_and_equal_to_faer(&sys, FillOrdering::NodeNestedDissection);
    assert!(
        largest >= 400,
        "largest supernode has {largest} columns: the chunked path is not exercised"
    );
}

/// Two unconnected grids (offset so their unknowns interleave in no block): the
/// elimination forest has several roots, each solved as its own tree; still bit-identical
/// at 1, 2 and 3 threads and equal to faer's solve up to the order of the sums.
#[test]
fn disconnected_grids_are_solved_as_independent_trees() {
    let s = [[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 2.0]];
    let s: Vec<Vec<f64>> = s.iter().map(|r| r.to_vec()).collect();
    let mut t = Vec::new();
    grid_triplets(40, &s, 0, &mut t);
    grid_triplets(24, &s, 3 * 40 * 40, &mut t);
    let sys = system(3 * (40 * 40 + 24 * 24), t);
    assert_bit_identical_and_equal_to_faer(&sys, FillOrdering::NodeNestedDissection);
}
