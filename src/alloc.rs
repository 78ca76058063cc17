//! A counting global allocator, for the size estimate of a scene: the bytes an element
//! keeps after it is built are measured by building one (see
//! [`crate::scene::SizeEstimate`]). The `ancf` binary installs it; a library user may too
//! (`#[global_allocator] static A: ancf::alloc::CountingAllocator = ancf::alloc::CountingAllocator;`),
//! else the estimate falls back to a bound from the element's size.
//!
//! Counting is off except inside [`measure_heap`], so the allocator costs one relaxed load
//! per allocation otherwise.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Threads inside [`measure_heap`]: the allocator looks at its thread-local counters only
/// when this is non-zero.
static MEASURING: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    // Const-initialised cells without destructors: safe to touch inside the allocator.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static CALLS: Cell<usize> = const { Cell::new(0) };
}

/// Adds `bytes` to the calling thread's count if it is measuring.
#[inline]
fn count(bytes: isize, call: bool) {
    if MEASURING.load(Ordering::Relaxed) == 0 {
        return;
    }
    let _ = COUNTING.try_with(|c| {
        if c.get() {
            let _ = LIVE.try_with(|l| l.set(l.get() + bytes));
            if call {
                let _ = CALLS.try_with(|n| n.set(n.get() + 1));
            }
        }
    });
}

/// The system allocator, counting the live bytes of a thread while it runs
/// [`measure_heap`].
pub struct CountingAllocator;

// SAFETY: every call forwards to the system allocator with the caller's layout and
// pointer unchanged; the counters are thread-local cells and one atomic.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size() as isize, true);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count(layout.size() as isize, true);
        System.alloc_zeroed(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count(-(layout.size() as isize), false);
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size as isize - layout.size() as isize, true);
        System.realloc(ptr, layout, new_size)
    }
}

/// Runs `f` and returns its value with the heap bytes it allocated on this thread and did
/// not free (what the value keeps), or `None` when [`CountingAllocator`] is not the global
/// allocator (no allocation was seen).
pub fn measure_heap<T>(f: impl FnOnce() -> T) -> (T, Option<usize>) {
    LIVE.with(|l| l.set(0));
    CALLS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    MEASURING.fetch_add(1, Ordering::SeqCst);
    let value = f();
    MEASURING.fetch_sub(1, Ordering::SeqCst);
    COUNTING.with(|c| c.set(false));
    let live = LIVE.with(Cell::get);
    let calls = CALLS.with(Cell::get);
    (value, (calls > 0).then_some(live.max(0) as usize))
}
