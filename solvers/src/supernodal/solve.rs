//! Tree-parallel solve with the supernodal `LDLᵀ` factor: `x ← P (L D Lᵀ)⁻¹ Pᵀ x`.
//!
//! The forward substitution `L y = b` is right-looking, as in faer's (and CHOLMOD's)
//! supernodal solve: supernode `d`, once its own rows are final, solves its diagonal block
//! and subtracts `L_{p,d} y_d` from the rows `p` of its pattern, streaming its columns once.
//! The rows a subtree rooted at `s` updates outside itself are ancestors of `s`, and they all
//! lie in the row pattern of `s` (the path theorem of the elimination tree: a nonzero
//! `L_{r,d}` with `r` above `s` implies `L_{r,s} ≠ 0`; Liu, SIAM J. Matrix Anal. Appl.
//! 11(1), 1990). So the subtree of each child of `s` gathers its outside updates in an
//! accumulator indexed by its root's pattern, the children's subtrees run in parallel, and
//! `s` adds the accumulators in ascending child order before solving its own block.
//!
//! The backward substitution `Lᵀ x = D⁻¹ y` runs the other way: supernode `s` needs the
//! final values on its pattern (all above it), so once `s` is solved each child's subtree
//! receives a copy of the values on the child's pattern and runs independently.
//!
//! Which subtrees run as one task is fixed by their factor storage
//! ([`SEQUENTIAL_SUBTREE_ENTRIES`]), not by the thread count, and each sum is formed in a
//! fixed order: the solution is bit-identical on any number of threads.

use super::{SupernodalTree, NONE};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_unit_lower_triangular_in_place, solve_unit_upper_triangular_in_place,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Subtrees with fewer factor entries than this are solved by one task, without spawning.
/// On a 64 × 64 plate (8.9·10⁶ entries) this leaves a few dozen parallel supernodes at the
/// top of the tree.
const SEQUENTIAL_SUBTREE_ENTRIES: usize = 1 << 17;

/// The factor `L D Lᵀ = P A Pᵀ` in faer's supernodal layout: per supernode a column-major
/// block of its columns, the unit lower diagonal block holding `D` on its diagonal, and
/// the rows of its pattern below.
pub(crate) struct Factor<'a> {
    pub(crate) tree: &'a SupernodalTree,
    pub(crate) values: &'a [f64],
    /// `forward[k]`: the unknown eliminated `k`-th.
    pub(crate) forward: &'a [usize],
}

impl Factor<'_> {
    /// Supernode `d`'s factor block and its part of `v` (a vector over columns `base..`).
    fn local<'v>(&self, d: usize, v: &'v mut [f64], base: usize) -> Local<'_, 'v> {
        let t = self.tree;
        let (begin, end) = (t.begin[d], t.end[d]);
        let ncols = end - begin;
        let pattern = t.pattern(d);
        let block = &self.values[t.val_ptr[d]..t.val_ptr[d + 1]];
        let (top, below) =
            MatRef::from_column_major_slice(block, ncols + pattern.len(), ncols).split_at_row(ncols);
        let (head, tail) = v.split_at_mut(end - base);
        Local {
            pattern,
            end,
            top,
            below,
            own: &mut head[begin - base..],
            tail,
        }
    }

    /// First (permuted) column of the subtree rooted at `s`.
    fn subtree_begin(&self, s: usize) -> usize {
        self.tree.begin[self.tree.first[s]]
    }

    fn is_sequential(&self, s: usize) -> bool {
        let t = self.tree;
        t.val_ptr[s + 1] - t.val_ptr[t.first[s]] < SEQUENTIAL_SUBTREE_ENTRIES
    }

    /// Solves `A x = b` in place (`x` holds `b` on entry), subtrees in parallel on the
    /// current rayon pool.
    pub(crate) fn solve_in_place(&self, x: &mut [f64]) {
        let mut y: Vec<f64> = self.forward.iter().map(|&i| x[i]).collect();
        let roots = self.root_slices(&mut y);
        roots.into_par_iter().with_max_len(1).for_each(|(r, y)| {
            self.forward_subtree(r, y, &mut []);
            self.backward_subtree(r, y, &[]);
        });
        for (&i, v) in self.forward.iter().zip(&y) {
            x[i] = *v;
        }
    }

    /// `y` split into the column ranges of the roots' subtrees.
    fn root_slices<'y>(&self, y: &'y mut [f64]) -> Vec<(usize, &'y mut [f64])> {
        let mut parts = Vec::with_capacity(self.tree.roots.len());
        let mut rest = y;
        for &r in &self.tree.roots {
            let len = self.tree.end[r] - self.subtree_begin(r);
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
            parts.push((r, head));
            rest = tail;
        }
        parts
    }

    /// `y` (the columns of the subtree rooted at `s`) split into the columns of the
    /// children's subtrees, and `s`'s own columns.
    fn child_slices<'y>(&self, s: usize, y: &'y mut [f64]) -> (Vec<(usize, &'y mut [f64])>, &'y mut [f64]) {
        let t = self.tree;
        let mut parts = Vec::with_capacity(t.children[s].len());
        let mut rest = y;
        for &c in &t.children[s] {
            let len = t.end[c] - self.subtree_begin(c);
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
            parts.push((c, head));
            rest = tail;
        }
        debug_assert_eq!(rest.len(), t.end[s] - t.begin[s]);
        (parts, rest)
    }

    /// Forward substitution and diagonal scaling on the subtree rooted at `s`: on return
    /// `y` (its columns) holds `D⁻¹ L⁻¹` applied to them, and `outside` (indexed by
    /// `s`'s pattern, zero on entry) the sum of the subtree's updates `L_{p,d} y_d` of
    /// the rows above it, which the caller subtracts.
    fn forward_subtree(&self, s: usize, y: &mut [f64], outside: &mut [f64]) {
        let t = self.tree;
        let base = self.subtree_begin(s);
        if self.is_sequential(s) {
            with_local_rows(t.pattern(s), |local| {
                for d in t.first[s]..=s {
                    self.forward_supernode(d, y, base, t.end[s], &|_, r| local[r], outside);
                }
            });
            return;
        }
        let pattern = t.pattern(s);
        let (children, own) = self.child_slices(s, y);
        let sums: Vec<(usize, Vec<f64>)> = children
            .into_par_iter()
            .with_max_len(1)
            .map(|(c, yc)| {
                let mut sum = vec![0.0; t.pattern(c).len()];
                self.forward_subtree(c, yc, &mut sum);
                (c, sum)
            })
            .collect();
        // The children's updates, in ascending child order: on `s`'s own columns, or
        // passed up on `s`'s pattern (which holds every row above `s` they reach).
        for (c, sum) in &sums {
            let mut k = 0;
            for (&r, v) in t.pattern(*c).iter().zip(sum) {
                if r < t.end[s] {
                    own[r - t.begin[s]] -= v;
                } else {
                    while pattern[k] < r {
                        k += 1;
                    }
                    outside[k] += v;
                }
            }
        }
        let own_base = t.begin[s];
        self.forward_supernode(s, own, own_base, t.end[s], &|k, _| k, outside);
    }

    /// Supernode `d`: `y_d ← L_{dd}⁻¹ y_d`, the updates `L_{p,d} y_d` of its pattern rows
    /// (rows below `inside_end` are in `y`, at offset `base`; the others, the `k`-th row
    /// `r` of the pattern, go to `outside[outside_index(k, r)]`), then `y_d ← D_d⁻¹ y_d`.
    fn forward_supernode(
        &self,
        d: usize,
        y: &mut [f64],
        base: usize,
        inside_end: usize,
        outside_index: &dyn Fn(usize, usize) -> usize,
        outside: &mut [f64],
    ) {
        let Local {
            pattern,
            end,
            top,
            below,
            own: yd,
            tail,
        } = self.local(d, y, base);
        let ncols = yd.len();
        let mut yd_mat = MatMut::from_column_major_slice_mut(yd, ncols, 1);
        solve_unit_lower_triangular_in_place(top, yd_mat.rb_mut(), Par::Seq);
        SOLVE_SCRATCH.with(|scratch| {
            let mut update = scratch.borrow_mut();
            update.resize(pattern.len(), 0.0);
            let update_mat = MatMut::from_column_major_slice_mut(&mut update[..], pattern.len(), 1);
            matmul(update_mat, Accum::Replace, below, yd_mat.rb(), 1.0, Par::Seq);
            for (k, (&r, u)) in pattern.iter().zip(update.iter()).enumerate() {
                if r < inside_end {
                    tail[r - end] -= u;
                } else {
                    outside[outside_index(k, r)] += u;
                }
            }
        });
        for (j, yj) in yd.iter_mut().enumerate() {
            *yj /= top[(j, j)];
        }
    }

    /// Backward substitution `x ← L⁻ᵀ x` on the subtree rooted at `s` (`x`: its columns),
    /// `above` the final values on `s`'s pattern.
    fn backward_subtree(&self, s: usize, x: &mut [f64], above: &[f64]) {
        let t = self.tree;
        let base = self.subtree_begin(s);
        if self.is_sequential(s) {
            with_local_rows(t.pattern(s), |local| {
                for d in (t.first[s]..=s).rev() {
                    self.backward_supernode(d, x, base, t.end[s], &|_, r| above[local[r]]);
                }
            });
            return;
        }
        let pattern = t.pattern(s);
        let (children, own) = self.child_slices(s, x);
        let own_base = t.begin[s];
        self.backward_supernode(s, own, own_base, t.end[s], &|k, _| above[k]);
        let own: &[f64] = own;
        children.into_par_iter().with_max_len(1).for_each(|(c, xc)| {
            let mut k = 0;
            let values: Vec<f64> = t
                .pattern(c)
                .iter()
                .map(|&r| {
                    if r < t.end[s] {
                        own[r - t.begin[s]]
                    } else {
                        while pattern[k] < r {
                            k += 1;
                        }
                        above[k]
                    }
                })
                .collect();
            self.backward_subtree(c, xc, &values);
        });
    }

    /// Supernode `d`: `x_d ← L_{dd}⁻ᵀ (x_d − L_{p,d}ᵀ x_p)`, the pattern values read from
    /// `x` (rows below `inside_end`, at offset `base`) or, for the `k`-th row `r` of the
    /// pattern, `value_above(k, r)`.
    fn backward_supernode(
        &self,
        d: usize,
        x: &mut [f64],
        base: usize,
        inside_end: usize,
        value_above: &dyn Fn(usize, usize) -> f64,
    ) {
        let Local {
            pattern,
            end,
            top,
            below,
            own: xd,
            tail,
        } = self.local(d, x, base);
        let ncols = xd.len();
        let mut xd_mat = MatMut::from_column_major_slice_mut(xd, ncols, 1);
        SOLVE_SCRATCH.with(|scratch| {
            let mut gathered = scratch.borrow_mut();
            gathered.clear();
            gathered.extend(pattern.iter().enumerate().map(|(k, &r)| {
                if r < inside_end {
                    tail[r - end]
                } else {
                    value_above(k, r)
                }
            }));
            let gathered_mat = MatRef::from_column_major_slice(&gathered[..], pattern.len(), 1);
            matmul(
                xd_mat.rb_mut(),
                Accum::Add,
                below.transpose(),
                gathered_mat,
                -1.0,
                Par::Seq,
            );
        });
        solve_unit_upper_triangular_in_place(top.transpose(), xd_mat, Par::Seq);
    }
}

/// One supernode `d` in a substitution: its factor block and its part of the vector.
struct Local<'f, 'v> {
    /// The rows below its diagonal block.
    pattern: &'f [usize],
    /// One past its last column.
    end: usize,
    /// `L_{dd}` (unit lower) with `D_d` on the diagonal.
    top: MatRef<'f, f64>,
    /// `L_{p,d}`, the rows of `pattern`.
    below: MatRef<'f, f64>,
    /// The vector on its columns.
    own: &'v mut [f64],
    /// The vector from column `end` on.
    tail: &'v mut [f64],
}

thread_local! {
    /// Per-thread scratch of the solve: the update or gathered values of one pattern.
    static SOLVE_SCRATCH: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
    /// Global (permuted) row → position in the current subtree root's pattern, `NONE`
    /// elsewhere.
    static LOCAL_ROWS: std::cell::RefCell<Vec<usize>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Runs `f` with a map from each row of `pattern` to its position (other rows: `NONE`).
fn with_local_rows<R>(pattern: &[usize], f: impl FnOnce(&[usize]) -> R) -> R {
    LOCAL_ROWS.with(|cell| {
        let mut local = cell.borrow_mut();
        if let Some(&last) = pattern.last() {
            if local.len() <= last {
                local.resize(last + 1, NONE);
            }
        }
        for (k, &r) in pattern.iter().enumerate() {
            local[r] = k;
        }
        let result = f(&local);
        for &r in pattern {
            local[r] = NONE;
        }
        result
    })
}
