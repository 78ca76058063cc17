//! Tree-parallel supernodal `LDLᵀ` numeric factorization on faer's symbolic analysis.
//!
//! The supernodal left-looking algorithm (Ng & Peyton, SIAM J. Sci. Comput. 14(5), 1993;
//! the scheme of faer's `factorize_supernodal_numeric_ldlt` and CHOLMOD's) computes
//! supernode `s` from the original columns of `P K Pᵀ` and the updates
//! `L_{·,d} D_d L_{s,d}ᵀ` of the supernodes `d` whose rows meet `s`. Every such `d` is a
//! descendant of `s` in the supernodal elimination tree, so the subtrees of different
//! children of a supernode are independent: they are factorized in parallel (rayon, one
//! task per child subtree), and `s` after them. The supernodes are numbered in a
//! postorder, so the values of a subtree form one contiguous range of the factor's
//! storage, which is split between the child tasks; no unsafe code is needed.
//!
//! Each supernode applies its updates in the same order (ascending `d`) and computes them
//! with the same dense kernels whatever the number of threads, so the factor is
//! bit-identical on any thread count: only which thread computes a subtree changes. The
//! factor has faer's layout (`SupernodalLdltRef`); each supernode also writes its pivots
//! (the diagonal of `D`) to a vector, so the pivot check reads them in order instead of
//! gathering the diagonals from the 10⁷ factor entries. The solves with the factor are
//! tree-parallel too (`Factor::solve_in_place`).
//!
//! At the top of the tree (the first separators of a nested dissection) there are too few
//! subtrees to keep the threads busy, while the largest supernodes gather the updates of
//! most of the tree: a supernode of at least `CHUNKED_UPDATE_COLUMNS` columns applies its
//! updates in parallel over fixed chunks of its columns (on a 64 × 64 plate this took the
//! two-thread speedup of the factorization from 1.56 to 1.67).
//!
//! faer's own numeric factorization is sequential over the supernodes and can parallelize
//! only inside the dense kernels of a supernode, which at the block sizes of a plate mesh
//! (tens of columns) cost more in task overhead than they gain: two threads were slower
//! than one (issue 16).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::{
    cholesky_in_place, cholesky_in_place_scratch, LdltRegularization,
};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_unit_lower_triangular_in_place;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

mod solve;
pub(crate) use solve::Factor;

/// Subtrees with fewer flops than this are factorized by one task, without spawning.
const SEQUENTIAL_SUBTREE_FLOPS: f64 = 2.0e6;

/// Supernodes with at least this many columns use faer's parallel dense kernels (with the
/// fixed degree [`crate::linear::FACTORIZATION_PARALLELISM`], so the partition of the sums
/// does not depend on the thread count); smaller ones the sequential kernels.
const PARALLEL_KERNEL_COLUMNS: usize = 192;

/// Supernodes with at least this many columns apply their updates in parallel over
/// chunks of [`UPDATE_CHUNK_COLUMNS`] columns.
const CHUNKED_UPDATE_COLUMNS: usize = 384;

/// Width of a column chunk of a large supernode's updates.
const UPDATE_CHUNK_COLUMNS: usize = 128;

const NONE: usize = usize::MAX;

/// Work arrays of one thread, reused from supernode to supernode (none of them is held
/// across a call that can run other tasks on this thread: the dense kernels after the
/// updates are outside the borrow).
#[derive(Default)]
struct Scratch {
    /// Global (permuted) row → local row of the current supernode, `NONE` elsewhere.
    local: Vec<usize>,
    /// The arrays [`apply_updates`] overwrites.
    work: Work,
}

/// The work arrays [`apply_updates`] overwrites.
#[derive(Default)]
struct Work {
    /// `L_{mid,d} D_d`.
    scaled: Vec<f64>,
    /// The update `L_{·,d} D_d L_{mid,d}ᵀ`.
    product: Vec<f64>,
    /// Local rows of the update rows.
    target: Vec<usize>,
    /// Runs `(first, end, first local row)` of consecutive local rows in `target`.
    runs: Vec<(usize, usize, usize)>,
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch::default());
}

/// The supernodal elimination tree and the update lists, computed once per symbolic
/// analysis.
#[derive(Debug)]
pub(crate) struct SupernodalTree {
    begin: Vec<usize>,
    end: Vec<usize>,
    val_ptr: Vec<usize>,
    /// Start of supernode `s`'s row pattern (below its diagonal block) in `rows`.
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// Children of each supernode (ascending), and the roots.
    children: Vec<Vec<usize>>,
    roots: Vec<usize>,
    /// First supernode of the subtree rooted at `s` (the subtree is `first[s]..=s`).
    first: Vec<usize>,
    /// The supernodes `d` that update `s` (ascending).
    updates: Vec<Vec<usize>>,
    /// Flops of the numeric factorization of the subtree rooted at `s`.
    subtree_flops: Vec<f64>,
    /// Flops on the longest root-to-leaf path of the tree (each supernode's own work).
    pub(crate) critical_path_flops: f64,
}

impl SupernodalTree {
    /// The tree of faer's supernodal analysis, or `None` if its supernodes are not in a
    /// postorder (then faer's own factorization is used).
    pub(crate) fn new(sym: &SymbolicSupernodalCholesky<usize>) -> Option<Self> {
        let ns = sym.n_supernodes();
        let begin: Vec<usize> = sym.supernode_begin().to_vec();
        let end: Vec<usize> = sym.supernode_end().to_vec();
        let val_ptr: Vec<usize> = sym.col_ptr_for_val().to_vec();
        let mut row_ptr = Vec::with_capacity(ns + 1);
        let mut rows = Vec::new();
        row_ptr.push(0);
        for s in 0..ns {
            rows.extend_from_slice(sym.supernode(s).pattern());
            row_ptr.push(rows.len());
        }
        let n = sym.nrows();
        let mut supernode_of = vec![0usize; n];
        for s in 0..ns {
            supernode_of[begin[s]..end[s]].fill(s);
        }
        let mut children = vec![Vec::new(); ns];
        let mut roots = Vec::new();
        let mut updates = vec![Vec::new(); ns];
        let mut own_flops = vec![0.0; ns];
        for s in 0..ns {
            let pattern = &rows[row_ptr[s]..row_ptr[s + 1]];
            match pattern.first() {
                Some(&r) => {
                    let p = supernode_of[r];
                    if p <= s {
                        return None;
                    }
                    children[p].push(s);
                }
                None => roots.push(s),
            }
            let mut last = usize::MAX;
            for &r in pattern {
                let t = supernode_of[r];
                if t != last {
                    updates[t].push(s);
                    last = t;
                }
            }
            let w = end[s] - begin[s];
            for t in 0..w {
                let c = (w - t - 1 + pattern.len()) as f64;
                own_flops[s] += c * (c + 3.0);
            }
        }
        // Postorder: each subtree is the contiguous range ending at its root.
        let mut first: Vec<usize> = (0..ns).collect();
        let mut subtree_flops = own_flops;
        let mut size = vec![1usize; ns];
        for s in 0..ns {
            for &c in &children[s] {
                first[s] = first[s].min(first[c]);
                size[s] += size[c];
                subtree_flops[s] += subtree_flops[c];
            }
            if s + 1 - first[s] != size[s] {
                return None;
            }
        }
        // The longest chain of dependent work: no schedule finishes before it.
        let mut critical = vec![0.0f64; ns];
        for s in 0..ns {
            let children_flops: f64 = children[s].iter().map(|&c| subtree_flops[c]).sum();
            let longest = children[s].iter().map(|&c| critical[c]).fold(0.0, f64::max);
            critical[s] = subtree_flops[s] - children_flops + longest;
        }
        let critical_path_flops = roots.iter().map(|&r| critical[r]).fold(0.0, f64::max);
        Some(Self {
            begin,
            end,
            val_ptr,
            row_ptr,
            rows,
            children,
            roots,
            first,
            updates,
            subtree_flops,
            critical_path_flops,
        })
    }

    fn pattern(&self, s: usize) -> &[usize] {
        &self.rows[self.row_ptr[s]..self.row_ptr[s + 1]]
    }
}

/// The matrix `A = P K Pᵀ` to factorize: `K`'s symmetric CSR pattern (both triangles) and
/// values, with the permutation (`forward[k]` = unknown eliminated `k`-th, `inverse` its
/// inverse).
pub(crate) struct PermutedMatrix<'a> {
    pub(crate) row_ptr: &'a [usize],
    pub(crate) col_idx: &'a [usize],
    pub(crate) values: &'a [f64],
    pub(crate) forward: &'a [usize],
    pub(crate) inverse: &'a [usize],
}

/// The part of the factor one task writes: the values of a range of consecutive supernodes
/// (a subtree in the postorder) and their pivots, the diagonal of `D` by column.
struct Part<'a> {
    values: &'a mut [f64],
    pivots: &'a mut [f64],
}

/// A zero pivot stopped the dense factorization of a supernode at this (permuted) column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ZeroPivot(pub(crate) usize);

/// Numeric `LDLᵀ` of `a` into `l_values` (faer's supernodal layout for the analysis the
/// tree came from) and its pivots, the diagonal of `D` by (permuted) column, into `pivots`;
/// subtrees in parallel on the current rayon pool.
pub(crate) fn factorize(
    tree: &SupernodalTree,
    a: &PermutedMatrix<'_>,
    regularization: &LdltRegularization<'_, f64>,
    l_values: &mut [f64],
    pivots: &mut [f64],
) -> Result<(), ZeroPivot> {
    // The roots' subtrees are consecutive ranges covering all supernodes.
    let whole = Part {
        values: l_values,
        pivots,
    };
    split_subtrees(tree, &tree.roots, whole, 0, 0)
        .into_par_iter()
        .with_max_len(1)
        .try_for_each(|(r, part)| factorize_subtree(tree, a, regularization, r, part))
}

/// Splits `part` (the storage of consecutive supernodes, starting at value offset `base`
/// and column `first_column`) into the parts of the subtrees rooted at `roots`, which
/// cover it in order.
fn split_subtrees<'a>(
    tree: &SupernodalTree,
    roots: &[usize],
    part: Part<'a>,
    base: usize,
    first_column: usize,
) -> Vec<(usize, Part<'a>)> {
    let mut parts = Vec::with_capacity(roots.len());
    let Part {
        values: mut rest_values,
        pivots: mut rest_pivots,
    } = part;
    let (mut offset, mut column) = (base, first_column);
    for &r in roots {
        let first = tree.first[r];
        debug_assert_eq!(tree.val_ptr[first], offset, "subtrees are contiguous");
        debug_assert_eq!(tree.begin[first], column, "subtrees are contiguous");
        let (values, tail) = std::mem::take(&mut rest_values).split_at_mut(tree.val_ptr[r + 1] - offset);
        let (pivots, pivots_tail) = std::mem::take(&mut rest_pivots).split_at_mut(tree.end[r] - column);
        parts.push((r, Part { values, pivots }));
        rest_values = tail;
        rest_pivots = pivots_tail;
        offset = tree.val_ptr[r + 1];
        column = tree.end[r];
    }
    parts
}

/// Factorizes the subtree rooted at `s`, whose storage is `part` (supernodes
/// `first[s]..=s`).
fn factorize_subtree(
    tree: &SupernodalTree,
    a: &PermutedMatrix<'_>,
    regularization: &LdltRegularization<'_, f64>,
    s: usize,
    part: Part<'_>,
) -> Result<(), ZeroPivot> {
    let first = tree.first[s];
    let (base, first_column) = (tree.val_ptr[first], tree.begin[first]);
    let (descendants, own) = part.values.split_at_mut(tree.val_ptr[s] - base);
    let (descendant_pivots, own_pivots) = part.pivots.split_at_mut(tree.begin[s] - first_column);
    let children = Part {
        values: &mut *descendants,
        pivots: descendant_pivots,
    };
    let parts = split_subtrees(tree, &tree.children[s], children, base, first_column);
    if tree.subtree_flops[s] < SEQUENTIAL_SUBTREE_FLOPS {
        for (c, part) in parts {
            factorize_subtree(tree, a, regularization, c, part)?;
        }
    } else {
        parts
            .into_par_iter()
            .with_max_len(1)
            .try_for_each(|(c, part)| factorize_subtree(tree, a, regularization, c, part))?;
    }
    factorize_supernode(tree, a, regularization, s, descendants, base, own, own_pivots)
}

/// Supernode `s` from `A`'s columns and its descendants' updates (`descendants`: the values
/// of supernodes `first[s]..s`, starting at storage offset `base`), into its storage `own`
/// and its pivots `own_pivots`.
#[allow(clippy::too_many_arguments)]
fn factorize_supernode(
    tree: &SupernodalTree,
    a: &PermutedMatrix<'_>,
    regularization: &LdltRegularization<'_, f64>,
    s: usize,
    descendants: &[f64],
    base: usize,
    own: &mut [f64],
    own_pivots: &mut [f64],
) -> Result<(), ZeroPivot> {
    let (begin, end) = (tree.begin[s], tree.end[s]);
    let pattern = tree.pattern(s);
    let ncols = end - begin;
    let nrows = ncols + pattern.len();
    own.fill(0.0);
    SCRATCH.with(|scratch| {
        let mut scratch = scratch.borrow_mut();
        let Scratch { local, work } = &mut *scratch;
        // The local row of each global (permuted) row of the supernode; reset below, so
        // the map is all NONE between supernodes.
        if local.len() < a.forward.len() {
            local.resize(a.forward.len(), NONE);
        }
        for (k, j) in (begin..end).enumerate() {
            local[j] = k;
        }
        for (k, &r) in pattern.iter().enumerate() {
            local[r] = ncols + k;
        }
        for j in begin..end {
            let column = &mut own[(j - begin) * nrows..(j - begin + 1) * nrows];
            let i = a.forward[j];
            let range = a.row_ptr[i]..a.row_ptr[i + 1];
            for (&c, &v) in a.col_idx[range.clone()].iter().zip(&a.values[range]) {
                let p = a.inverse[c];
                if p >= j {
                    column[local[p]] += v;
                }
            }
        }
        if ncols < CHUNKED_UPDATE_COLUMNS {
            let cols = Columns {
                first: begin,
                end,
                offset: 0,
                nrows,
            };
            apply_updates(tree, s, &cols, &|r| local[r], descendants, base, own, work);
        }
        local[begin..end].fill(NONE);
        for &r in pattern {
            local[r] = NONE;
        }
    });
    if ncols >= CHUNKED_UPDATE_COLUMNS {
        // A large supernode (a top separator) gathers the updates of most of the tree,
        // with nothing left to run beside it: its columns are updated in parallel, in
        // chunks of a fixed width (the same chunks at any thread count, so the factor stays
        // bit-identical). The local row of a global row is found by a binary search, so no
        // task shares a map.
        let local_row = |r: usize| {
            if r < end {
                r - begin
            } else {
                ncols + pattern.partition_point(|&p| p < r)
            }
        };
        own.par_chunks_mut(UPDATE_CHUNK_COLUMNS * nrows)
            .enumerate()
            .for_each(|(k, chunk)| {
                let first = begin + k * UPDATE_CHUNK_COLUMNS;
                let cols = Columns {
                    first,
                    end: (first + UPDATE_CHUNK_COLUMNS).min(end),
                    offset: first - begin,
                    nrows,
                };
                SCRATCH.with(|scratch| {
                    let work = &mut scratch.borrow_mut().work;
                    apply_updates(tree, s, &cols, &local_row, descendants, base, chunk, work);
                });
            });
    }
    let ls = MatMut::from_column_major_slice_mut(own, nrows, ncols);
    let par = if ncols >= PARALLEL_KERNEL_COLUMNS {
        Par::rayon(crate::linear::FACTORIZATION_PARALLELISM)
    } else {
        Par::Seq
    };
    let (mut top, mut bottom) = ls.split_at_row_mut(ncols);
    let mut buffer = MemBuffer::new(cholesky_in_place_scratch::<f64>(ncols, par, Default::default()));
    cholesky_in_place(
        top.rb_mut(),
        *regularization,
        par,
        MemStack::new(&mut buffer),
        Default::default(),
    )
    .map_err(|e| match e {
        faer::linalg::cholesky::ldlt::factor::LdltError::ZeroPivot { index } => ZeroPivot(begin + index),
    })?;
    for j in 0..ncols {
        own_pivots[j] = top[(j, j)];
        for i in 0..j {
            top[(i, j)] = 0.0;
        }
    }
    solve_unit_lower_triangular_in_place(top.rb(), bottom.rb_mut().transpose_mut(), par);
    for j in 0..ncols {
        let inv = 1.0 / top[(j, j)];
        for i in 0..pattern.len() {
            bottom[(i, j)] *= inv;
        }
    }
    Ok(())
}

/// Columns `first .. end` (global, permuted) of a supernode with `nrows` rows, the first of
/// them its local column `offset`.
struct Columns {
    first: usize,
    end: usize,
    offset: usize,
    nrows: usize,
}

/// Subtracts from the columns `cols` of supernode `s` (`own`: those columns, column-major)
/// the updates `L_{·,d} D_d L_{cols,d}ᵀ` of every supernode `d` that updates `s`, in
/// ascending `d`, lower part only. `local` maps a global (permuted) row of `s` to its local
/// row.
#[allow(clippy::too_many_arguments)]
fn apply_updates<F: Fn(usize) -> usize>(
    tree: &SupernodalTree,
    s: usize,
    cols: &Columns,
    local: &F,
    descendants: &[f64],
    base: usize,
    own: &mut [f64],
    work: &mut Work,
) {
    let Work {
        scaled,
        product,
        target,
        runs,
    } = work;
    let nrows = cols.nrows;
    for &d in &tree.updates[s] {
        let d_pattern = tree.pattern(d);
        let d_ncols = tree.end[d] - tree.begin[d];
        let d_nrows = d_ncols + d_pattern.len();
        let start = d_pattern.partition_point(|&r| r < cols.first);
        let mid = d_pattern[start..].partition_point(|&r| r < cols.end);
        if mid == 0 {
            continue;
        }
        let ld = MatRef::from_column_major_slice(
            &descendants[tree.val_ptr[d] - base..tree.val_ptr[d + 1] - base],
            d_nrows,
            d_ncols,
        );
        let m = d_pattern.len() - start;
        target.clear();
        target.extend(d_pattern[start..].iter().map(|&r| local(r)));
        // W = L_{mid,d} D_d, then T = L_{mid∪below,d} Wᵀ (both overwritten whole).
        let l_update = ld.subrows(d_ncols + start, m);
        let l_mid = l_update.subrows(0, mid);
        if scaled.len() < mid * d_ncols {
            scaled.resize(mid * d_ncols, 0.0);
        }
        let mut w = MatMut::from_column_major_slice_mut(&mut scaled[..mid * d_ncols], mid, d_ncols);
        for c in 0..d_ncols {
            let dc = ld[(c, c)];
            let (src, dst) = (l_mid.col(c), w.rb_mut().col_mut(c));
            for (x, &y) in dst.iter_mut().zip(src.iter()) {
                *x = y * dc;
            }
        }
        if product.len() < m * mid {
            product.resize(m * mid, 0.0);
        }
        let t = MatMut::from_column_major_slice_mut(&mut product[..m * mid], m, mid);
        matmul(t, Accum::Replace, l_update, w.rb().transpose(), 1.0, Par::Seq);
        // Runs of consecutive local rows (a node's unknowns stay together in the
        // ordering, so runs are usually whole node blocks): each is one contiguous
        // subtraction instead of an indexed scatter.
        runs.clear();
        let mut r0 = 0;
        for r in 1..=m {
            if r == m || target[r] != target[r - 1] + 1 {
                runs.push((r0, r, target[r0]));
                r0 = r;
            }
        }
        // Lower part only: rows r ≥ c of update column c.
        for c in 0..mid {
            let j = target[c] - cols.offset;
            let column = &mut own[j * nrows..(j + 1) * nrows];
            let src = &product[c * m..(c + 1) * m];
            for &(r0, r1, t0) in runs.iter().filter(|run| run.1 > c) {
                let a = r0.max(c);
                let dst = &mut column[t0 + (a - r0)..t0 + (r1 - r0)];
                for (x, &v) in dst.iter_mut().zip(&src[a..r1]) {
                    *x -= v;
                }
            }
        }
    }
}
