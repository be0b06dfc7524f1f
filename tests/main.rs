//! Workspace-level integration tests (one test binary; one module per topic).

mod alloc;
mod chains;
mod experiments;
mod fuzz_regressions;
mod fuzzy;
mod fuzzy_adaptive;
mod fuzzylite_suite;
mod hardware;
mod layout;
mod llama_pa10;
mod plants;
mod position_interface;
mod robust_adaptive;
mod safety;
mod sweep;
mod transitions;

/// A global allocator that counts allocations made on the current thread, so
/// a test can show that a control step allocates nothing.
pub mod counting {
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    pub struct Counting;

    thread_local! {
        static COUNT: Cell<u64> = const { Cell::new(0) };
    }

    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    /// Allocations made on this thread so far.
    pub fn allocations() -> u64 {
        COUNT.with(|c| c.get())
    }
}

#[global_allocator]
static GLOBAL: counting::Counting = counting::Counting;
