//! Work arrays reused across evaluations on a thread.
//!
//! The accumulations need arrays of up to some 100 kB per evaluation (the 48-dof element's
//! GEMM operands). A fresh allocation of that size is returned to the system when freed,
//! and touching it again page-faults on every evaluation; a per-thread pool keeps them.

use std::cell::RefCell;
use std::thread::LocalKey;

/// A thread's pool of work arrays of `T` (declare with `thread_local!`).
pub type Pool<T> = LocalKey<RefCell<Vec<Vec<T>>>>;

/// Most arrays a pool keeps.
const KEEP: usize = 8;

/// An array of `len` entries from `pool` (one already large enough if the pool has it),
/// every entry `fill`.
pub fn take<T: Copy>(pool: &'static Pool<T>, len: usize, fill: T) -> Vec<T> {
    let mut v = pop(pool, len);
    v.clear();
    v.resize(len, fill);
    v
}

/// An array of `len` entries from `pool` with whatever values it held (`fill` beyond
/// them): for arrays the caller overwrites entirely before reading.
pub fn take_overwritten<T: Copy>(pool: &'static Pool<T>, len: usize, fill: T) -> Vec<T> {
    let mut v = pop(pool, len);
    v.resize(len, fill);
    v
}

/// Return an array to `pool` (at most eight are kept).
pub fn give<T>(pool: &'static Pool<T>, v: Vec<T>) {
    pool.with(|p| {
        let mut p = p.borrow_mut();
        if p.len() < KEEP {
            p.push(v);
        }
    });
}

fn pop<T>(pool: &'static Pool<T>, len: usize) -> Vec<T> {
    pool.with(|p| {
        let mut p = p.borrow_mut();
        match p.iter().position(|v| v.capacity() >= len) {
            Some(i) => p.swap_remove(i),
            None => p.pop().unwrap_or_else(|| Vec::with_capacity(len)),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        static POOL: RefCell<Vec<Vec<f64>>> = const { RefCell::new(Vec::new()) };
    }

    #[test]
    fn arrays_come_back_zeroed_or_as_left() {
        let mut a = take(&POOL, 4, 0.0);
        a.copy_from_slice(&[1.0, 2.0, 3.0, 4.0]);
        give(&POOL, a);
        assert_eq!(take_overwritten(&POOL, 3, 0.0), vec![1.0, 2.0, 3.0]);
        let b = vec![5.0; 10];
        give(&POOL, b);
        assert_eq!(take(&POOL, 6, 0.0), vec![0.0; 6]);
    }
}
