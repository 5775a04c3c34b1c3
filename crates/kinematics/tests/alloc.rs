//! The hot path allocates nothing: a counting global allocator watches FK,
//! the Jacobian, manipulability with its gradient, and full RMRC solves
//! (with the floor and self-collision checks of capsules and of hulls).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use graspmap_kinematics::{
    RmrcOptions, forward_kinematics, jacobian, manipulability_gradient, rmrc,
};

use crate::common::*;

pub struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts on the side.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(|c| c.get());
    f();
    ALLOCS.with(|c| c.get()) - before
}

#[test]
fn hot_path_allocates_nothing() {
    for name in ["ur5", "panda", "ur5-ros"] {
        let r = robot(name);
        let model = &r.arm;
        let mut data = model.new_data();
        let mut rng = Rng(9);
        let qs: Vec<Vec<f64>> = (0..50).map(|_| rng.config(model)).collect();
        let targets: Vec<_> = qs
            .iter()
            .map(|q| *forward_kinematics(model, &mut data, q))
            .collect();
        let opts = RmrcOptions::default();
        let mut grad = vec![0.0; model.dof()];
        let n = allocations_in(|| {
            for (q, t) in qs.iter().zip(&targets) {
                forward_kinematics(model, &mut data, q);
                jacobian(model, &mut data, q);
                manipulability_gradient(model, &mut data, q, &mut grad);
                rmrc(model, &mut data, r.home(), t, &opts);
            }
        });
        assert_eq!(n, 0, "{name}: {n} allocations on the hot path");
    }
}
