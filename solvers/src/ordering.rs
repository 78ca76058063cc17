//! Fill-reducing orderings computed on the graph of node blocks.
//!
//! An ANCF tangent couples the unknowns of a node all together: every element that holds
//! one of a node's coordinates holds all of them, so the rows of a node's unknowns have the
//! same sparsity pattern. Such rows are *indistinguishable* (George & Liu, *Computer
//! Solution of Large Sparse Positive Definite Systems*, 1981, §5.4; the supervariables of
//! Duff & Reid): an elimination order that keeps them together loses nothing, and the
//! graph with one vertex per block is ~9× smaller (3 vectors × 3 components per node of
//! the thin 36-dof elements) than the scalar one. [`supervariable_blocks`] finds the
//! blocks from the pattern alone (consecutive rows with identical columns, which is how the
//! model numbers a node's unknowns), [`compressed_graph`] builds the block graph, and the
//! ordering of the block graph is expanded block by block ([`expand_block_permutation`]),
//! so that every supernode of the factor holds whole node blocks.
//!
//! Two orderings of the block graph are available ([`FillOrdering`]): approximate minimum
//! degree (Amestoy, Davis & Duff, SIAM J. Matrix Anal. Appl. 17(4), 1996; faer's
//! implementation) and nested dissection (George, SIAM J. Numer. Anal. 10(2), 1973) by
//! METIS's multilevel node bisection (Karypis & Kumar, SIAM J. Sci. Comput. 20(1), 1998;
//! `METIS_NodeND` through the `metis` crate).

use ancf_core::system::SparsityPattern;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMatRef;
use serde::{Deserialize, Serialize};

/// The fill-reducing ordering of the `LDLᵀ` factorization.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FillOrdering {
    /// [`FillOrdering::NodeNestedDissection`] on graphs of more than
    /// [`AUTO_NESTED_DISSECTION_BLOCKS`] node blocks, [`FillOrdering::ScalarAmd`] on
    /// smaller ones (default). Measured on the B1 plate of thin 36-dof elements: at 16² and
    /// 32² AMD's factor has 5–15 % fewer flops and the factorization is too small to gain
    /// from threads; at 64² nested dissection has 2 % fewer flops and 1.7× the tree
    /// parallelism (flops over the critical path: 5.2 against 3.0), at 128² 2 % more
    /// flops and 1.5× the parallelism.
    #[default]
    Auto,
    /// Approximate minimum degree on the scalar pattern (one vertex per unknown).
    ScalarAmd,
    /// Approximate minimum degree on the graph of node blocks, expanded to the unknowns.
    NodeAmd,
    /// Nested dissection (METIS) on the graph of node blocks, expanded to the unknowns:
    /// a balanced elimination tree for the tree-parallel factorization.
    NodeNestedDissection,
}

impl FillOrdering {
    /// All orderings, for comparisons.
    pub const ALL: [FillOrdering; 4] = [
        FillOrdering::Auto,
        FillOrdering::ScalarAmd,
        FillOrdering::NodeAmd,
        FillOrdering::NodeNestedDissection,
    ];

    /// The ordering used for `p`: [`FillOrdering::Auto`] resolved by the number of node
    /// blocks, any other ordering itself.
    pub fn resolve(self, p: &SparsityPattern) -> FillOrdering {
        match self {
            FillOrdering::Auto if supervariable_blocks(p).len() > AUTO_NESTED_DISSECTION_BLOCKS + 1 => {
                FillOrdering::NodeNestedDissection
            }
            FillOrdering::Auto => FillOrdering::ScalarAmd,
            m => m,
        }
    }

    /// The name used in scene files and reports.
    pub fn name(self) -> &'static str {
        match self {
            FillOrdering::Auto => "auto",
            FillOrdering::ScalarAmd => "scalar_amd",
            FillOrdering::NodeAmd => "node_amd",
            FillOrdering::NodeNestedDissection => "node_nested_dissection",
        }
    }
}

/// The number of node blocks from which [`FillOrdering::Auto`] chooses nested dissection.
pub const AUTO_NESTED_DISSECTION_BLOCKS: usize = 2000;

/// A permutation `forward[k] = i` (unknown `i` is eliminated `k`-th) and its inverse
/// `inverse[i] = k`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Permutation {
    /// Elimination position → unknown.
    pub forward: Vec<usize>,
    /// Unknown → elimination position.
    pub inverse: Vec<usize>,
}

impl Permutation {
    fn from_forward(forward: Vec<usize>) -> Self {
        let mut inverse = vec![0; forward.len()];
        for (k, &i) in forward.iter().enumerate() {
            inverse[i] = k;
        }
        Self { forward, inverse }
    }
}

/// The starts of the maximal runs of consecutive rows with identical column sets, and
/// `n` at the end (`blocks[b]..blocks[b + 1]` are the rows of block `b`). The pattern must
/// be symmetric and hold its diagonal (as [`SparsityPattern`] does), so two consecutive
/// identical rows `i, i + 1` couple with each other and a column of a row always comes
/// with its whole block.
pub fn supervariable_blocks(p: &SparsityPattern) -> Vec<usize> {
    let row = |i: usize| &p.col_idx[p.row_ptr[i]..p.row_ptr[i + 1]];
    let mut blocks = Vec::with_capacity(p.n / 3 + 2);
    for i in 0..p.n {
        if i == 0 || row(i) != row(i - 1) {
            blocks.push(i);
        }
    }
    blocks.push(p.n);
    blocks
}

/// The graph of the blocks (one vertex per block, an edge where two blocks' unknowns
/// couple, the diagonal kept) as a symmetric CSR/CSC pattern `(row_ptr, col_idx)`.
pub fn compressed_graph(p: &SparsityPattern, blocks: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let n_blocks = blocks.len() - 1;
    let mut block_of = vec![0usize; p.n];
    for b in 0..n_blocks {
        block_of[blocks[b]..blocks[b + 1]].fill(b);
    }
    let mut row_ptr = Vec::with_capacity(n_blocks + 1);
    row_ptr.push(0);
    let mut col_idx = Vec::with_capacity(p.nnz() / 9 + n_blocks);
    for b in 0..n_blocks {
        let i = blocks[b];
        // Columns are sorted and come in whole blocks: the first of each block stands for it.
        for &j in &p.col_idx[p.row_ptr[i]..p.row_ptr[i + 1]] {
            let c = block_of[j];
            if col_idx.len() == row_ptr[b] || col_idx.last() != Some(&c) {
                col_idx.push(c);
            }
        }
        row_ptr.push(col_idx.len());
    }
    (row_ptr, col_idx)
}

/// The unknowns' permutation of a block permutation (`block_forward[k]` = the block
/// eliminated `k`-th): each block's unknowns in their order, block after block.
pub fn expand_block_permutation(blocks: &[usize], block_forward: &[usize]) -> Permutation {
    let n = *blocks.last().unwrap_or(&0);
    let mut forward = Vec::with_capacity(n);
    for &b in block_forward {
        forward.extend(blocks[b]..blocks[b + 1]);
    }
    Permutation::from_forward(forward)
}

/// Approximate minimum degree of a symmetric pattern `(row_ptr, col_idx)` with `n`
/// vertices: the forward permutation.
fn amd(n: usize, row_ptr: &[usize], col_idx: &[usize]) -> Result<Vec<usize>, String> {
    let mut forward = vec![0usize; n];
    let mut inverse = vec![0usize; n];
    if n == 0 {
        return Ok(forward);
    }
    let a = SymbolicSparseColMatRef::new_checked(n, n, row_ptr, None, col_idx);
    let mut buffer = MemBuffer::try_new(faer::sparse::linalg::amd::order_scratch::<usize>(
        n,
        col_idx.len(),
    ))
    .map_err(|e| format!("{e:?}"))?;
    faer::sparse::linalg::amd::order(
        &mut forward,
        &mut inverse,
        a,
        Default::default(),
        MemStack::new(&mut buffer),
    )
    .map_err(|e| format!("{e:?}"))?;
    Ok(forward)
}

/// Nested dissection (METIS `NodeND`) of a symmetric pattern `(row_ptr, col_idx)` whose
/// vertex `v` stands for `weight[v]` unknowns: the forward permutation. METIS wants the
/// graph without self loops; with its default options (a fixed seed) and one call at a
/// time the ordering is the same on every run.
fn nested_dissection(row_ptr: &[usize], col_idx: &[usize], weight: &[usize]) -> Result<Vec<usize>, String> {
    let n = weight.len();
    let idx =
        |v: usize| metis_sys::idx_t::try_from(v).map_err(|_| format!("graph too large for METIS ({v})"));
    let mut xadj = Vec::with_capacity(n + 1);
    let mut adjncy = Vec::with_capacity(col_idx.len());
    xadj.push(0);
    for i in 0..n {
        for &j in &col_idx[row_ptr[i]..row_ptr[i + 1]] {
            if j != i {
                adjncy.push(idx(j)?);
            }
        }
        xadj.push(idx(adjncy.len())?);
    }
    if adjncy.is_empty() {
        // No edges (METIS refuses an empty adjacency): any order is fill-free.
        return Ok((0..n).collect());
    }
    let mut vwgt = weight.iter().map(|&w| idx(w)).collect::<Result<Vec<_>, _>>()?;
    let mut nvtxs = idx(n)?;
    let mut options = [0 as metis_sys::idx_t; metis_sys::METIS_NOPTIONS as usize];
    let mut perm = vec![0 as metis_sys::idx_t; n];
    let mut iperm = vec![0 as metis_sys::idx_t; n];
    // METIS keeps its random number generator in global state (GKlib), reseeded at the
    // start of each call: two calls at once (solves on several threads, e.g. a study's
    // parallel jobs) interleave their draws and return different orderings from run to
    // run. One call at a time makes the ordering the same on every run.
    static METIS: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one_at_a_time = METIS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    // SAFETY: every pointer is to a live buffer of the length METIS reads or writes:
    // `xadj` n + 1, `adjncy` xadj[n], `vwgt`, `perm`, `iperm` n, `options`
    // METIS_NOPTIONS; METIS keeps none of them after returning.
    let status = unsafe {
        metis_sys::METIS_SetDefaultOptions(options.as_mut_ptr());
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            vwgt.as_mut_ptr(),
            options.as_mut_ptr(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(format!("METIS nested dissection failed (status {status})"));
    }
    // METIS's `iperm[v]` is the elimination position of vertex v, `perm` its inverse.
    perm.iter()
        .map(|&v| usize::try_from(v).map_err(|_| "METIS returned a negative index".to_string()))
        .collect()
}

/// The ordering `forward` of a symmetric pattern `(row_ptr, col_idx)` reordered to a
/// postorder of its elimination tree (Liu, SIAM J. Matrix Anal. Appl. 11(1), 1990: the
/// tree by path-compressed ancestor walks, then a depth-first numbering). A postorder has
/// the same fill and operation count, and numbers every subtree contiguously, which the
/// tree-parallel factorization ([`crate::supernodal`]) needs; AMD's orderings are
/// postordered already, nested dissection's are not.
fn postorder(row_ptr: &[usize], col_idx: &[usize], forward: &[usize]) -> Vec<usize> {
    const NONE: usize = usize::MAX;
    let n = forward.len();
    let mut inverse = vec![0usize; n];
    for (k, &i) in forward.iter().enumerate() {
        inverse[i] = k;
    }
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for (k, &i) in forward.iter().enumerate() {
        for &j in &col_idx[row_ptr[i]..row_ptr[i + 1]] {
            let mut r = inverse[j];
            if r >= k {
                continue;
            }
            // Walk from r to the root of its current subtree, compressing the path to k.
            while ancestor[r] != NONE && ancestor[r] != k {
                let next = ancestor[r];
                ancestor[r] = k;
                r = next;
            }
            if ancestor[r] == NONE {
                ancestor[r] = k;
                parent[r] = k;
            }
        }
    }
    // Children lists (ascending), then an iterative depth-first postorder from each root.
    let mut child_ptr = vec![0usize; n + 1];
    for &p in &parent {
        if p != NONE {
            child_ptr[p + 1] += 1;
        }
    }
    for k in 0..n {
        child_ptr[k + 1] += child_ptr[k];
    }
    let mut children = vec![0usize; child_ptr[n]];
    let mut fill = child_ptr.clone();
    for (k, &p) in parent.iter().enumerate() {
        if p != NONE {
            children[fill[p]] = k;
            fill[p] += 1;
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for root in (0..n).filter(|&k| parent[k] == NONE) {
        stack.push((root, child_ptr[root]));
        while let Some((v, next)) = stack.last_mut() {
            if *next < child_ptr[*v + 1] {
                let c = children[*next];
                *next += 1;
                stack.push((c, child_ptr[c]));
            } else {
                order.push(forward[*v]);
                stack.pop();
            }
        }
    }
    order
}

/// The fill-reducing permutation of the unknowns of `p` by `method` (see the
/// [module docs](self)). An error only for a backend failure (out of memory).
pub fn fill_reducing_permutation(p: &SparsityPattern, method: FillOrdering) -> Result<Permutation, String> {
    match method {
        FillOrdering::Auto => fill_reducing_permutation(p, method.resolve(p)),
        FillOrdering::ScalarAmd => amd(p.n, &p.row_ptr, &p.col_idx).map(Permutation::from_forward),
        FillOrdering::NodeAmd | FillOrdering::NodeNestedDissection => {
            let blocks = supervariable_blocks(p);
            let (row_ptr, col_idx) = compressed_graph(p, &blocks);
            let n_blocks = blocks.len() - 1;
            let block_forward = if method == FillOrdering::NodeAmd {
                amd(n_blocks, &row_ptr, &col_idx)?
            } else {
                let weight: Vec<usize> = blocks.windows(2).map(|w| w[1] - w[0]).collect();
                postorder(
                    &row_ptr,
                    &col_idx,
                    &nested_dissection(&row_ptr, &col_idx, &weight)?,
                )
            };
            Ok(expand_block_permutation(&blocks, &block_forward))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pattern of a path of `m` nodes with `d` unknowns each, neighbours coupled.
    fn node_path(m: usize, d: usize) -> SparsityPattern {
        let n = m * d;
        let mut row_ptr = vec![0];
        let mut col_idx = Vec::new();
        for i in 0..n {
            let node = i / d;
            let lo = node.saturating_sub(1) * d;
            let hi = ((node + 2).min(m)) * d;
            col_idx.extend(lo..hi);
            row_ptr.push(col_idx.len());
        }
        SparsityPattern { n, row_ptr, col_idx }
    }

    #[test]
    fn blocks_are_the_nodes() {
        let p = node_path(5, 3);
        assert_eq!(supervariable_blocks(&p), vec![0, 3, 6, 9, 12, 15]);
        let (rp, ci) = compressed_graph(&p, &supervariable_blocks(&p));
        assert_eq!(rp, vec![0, 2, 5, 8, 11, 13]);
        assert_eq!(ci, vec![0, 1, 0, 1, 2, 1, 2, 3, 2, 3, 4, 3, 4]);
    }

    #[test]
    fn every_ordering_is_a_permutation_keeping_blocks_together() {
        let p = node_path(40, 9);
        for method in FillOrdering::ALL {
            let perm = fill_reducing_permutation(&p, method).unwrap();
            let mut seen = vec![false; p.n];
            for (k, &i) in perm.forward.iter().enumerate() {
                assert!(!seen[i]);
                seen[i] = true;
                assert_eq!(perm.inverse[i], k);
            }
            if method.resolve(&p) != FillOrdering::ScalarAmd {
                for chunk in perm.forward.chunks(9) {
                    assert!(chunk.windows(2).all(|w| w[1] == w[0] + 1) && chunk[0] % 9 == 0);
                }
            }
        }
    }

    /// The pattern of an `m × m` grid of nodes with `d` unknowns each, coupled to their
    /// eight neighbours (bilinear quadrilaterals).
    fn node_grid(m: usize, d: usize) -> SparsityPattern {
        let n = m * m * d;
        let mut row_ptr = vec![0];
        let mut col_idx = Vec::new();
        for i in 0..n {
            let (node, _) = (i / d, i % d);
            let (x, y) = (node % m, node / m);
            let mut cols = Vec::new();
            for yy in y.saturating_sub(1)..(y + 2).min(m) {
                for xx in x.saturating_sub(1)..(x + 2).min(m) {
                    let other = yy * m + xx;
                    cols.extend(other * d..(other + 1) * d);
                }
            }
            cols.sort_unstable();
            col_idx.extend(cols);
            row_ptr.push(col_idx.len());
        }
        SparsityPattern { n, row_ptr, col_idx }
    }

    /// METIS's random number generator is global: orderings computed on several threads at
    /// once must still be the one computed alone (it was not, before the calls were
    /// serialized: the tree-parallel test failed in about a quarter of its runs).
    #[test]
    fn nested_dissection_is_the_same_from_concurrent_threads() {
        let p = node_grid(30, 3);
        let alone = fill_reducing_permutation(&p, FillOrdering::NodeNestedDissection)
            .unwrap()
            .forward;
        std::thread::scope(|scope| {
            let runs: Vec<_> = (0..4)
                .map(|_| {
                    scope.spawn(|| {
                        (0..8)
                            .map(|_| {
                                fill_reducing_permutation(&p, FillOrdering::NodeNestedDissection)
                                    .unwrap()
                                    .forward
                            })
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for run in runs {
                for forward in run.join().unwrap() {
                    assert!(forward == alone, "a concurrent nested dissection differs");
                }
            }
        });
    }

    /// Nested dissection of a 2-D grid has `O(n log n)` fill against the band ordering's
    /// `O(n^1.5)` (George 1973): on 40 × 40 nodes it must beat the natural (band) order
    /// clearly, and the approximate-minimum-degree orderings too. This also pins the
    /// direction of METIS's permutation (its inverse would give more fill than the band).
    #[test]
    fn orderings_reduce_fill_on_a_grid() {
        use crate::linear::{LinearSolverOptions, SparseSymmetricSolver};
        let p = node_grid(40, 3);
        let fill = |ordering: Option<Permutation>, method: FillOrdering| {
            let options = LinearSolverOptions {
                ordering: method,
                ..Default::default()
            };
            let s =
                SparseSymmetricSolver::with_ordering(&p, options, ordering.map(|o| (o.forward, o.inverse)))
                    .unwrap();
            s.factor_statistics().unwrap().factor_nonzeros
        };
        let natural = fill(
            Some(Permutation::from_forward((0..p.n).collect())),
            FillOrdering::ScalarAmd,
        );
        let nd = fill(None, FillOrdering::NodeNestedDissection);
        let node_amd = fill(None, FillOrdering::NodeAmd);
        let scalar_amd = fill(None, FillOrdering::ScalarAmd);
        assert!(nd < 0.6 * natural, "ND {nd} vs natural {natural}");
        assert!(
            node_amd < 0.8 * natural,
            "node AMD {node_amd} vs natural {natural}"
        );
        assert!(
            scalar_amd < 0.8 * natural,
            "scalar AMD {scalar_amd} vs natural {natural}"
        );
    }

    /// The postorder has the fill of the order it reorders, and the tree-parallel
    /// factorization accepts nested dissection's (postordered) supernodes.
    #[test]
    fn postorder_keeps_fill() {
        use crate::linear::{LinearSolverOptions, SparseSymmetricSolver};
        let p = node_grid(30, 2);
        let blocks = supervariable_blocks(&p);
        let (rp, ci) = compressed_graph(&p, &blocks);
        let weight: Vec<usize> = blocks.windows(2).map(|w| w[1] - w[0]).collect();
        let nd = nested_dissection(&rp, &ci, &weight).unwrap();
        let post = postorder(&rp, &ci, &nd);
        let analyse = |block_forward: &[usize], supernodal| {
            let o = expand_block_permutation(&blocks, block_forward);
            let options = LinearSolverOptions {
                supernodal,
                ..Default::default()
            };
            SparseSymmetricSolver::with_ordering(&p, options, Some((o.forward, o.inverse))).unwrap()
        };
        // The exact fill is the simplicial factor's (supernodes add relaxation zeros).
        let fill = |block_forward: &[usize]| {
            analyse(block_forward, crate::linear::SupernodalMode::Never)
                .factor_statistics()
                .unwrap()
                .factor_nonzeros
        };
        assert_eq!(fill(&nd), fill(&post));
        assert!(analyse(&post, crate::linear::SupernodalMode::Always).has_tree_parallel_factorization());
    }
}
