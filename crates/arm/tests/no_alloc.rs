//! The evaluation paths allocate nothing: a counting global allocator around each call.
mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use arm::*;
use nalgebra::Vector3;

struct Counting;

thread_local! {
    static ACTIVE: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

fn bump() {
    let _ = ACTIVE.try_with(|a| {
        if a.get() {
            let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        }
    });
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    ACTIVE.with(|a| a.set(true));
    f();
    ACTIVE.with(|a| a.set(false));
    COUNT.with(|c| c.get())
}

#[test]
fn evaluation_paths_allocate_nothing() {
    // The counter works:
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);

    let model = common::shipped_arm();
    let mut d = Data::new(&model);
    let plane = Plane::new(Vector3::z(), 0.05).unwrap();
    let part = Partition::new(&model, "shoulder").unwrap();
    let mut t = PlaneTerms::new(&model);
    let mut r = Reduced::new(&model, 1);
    let (q, v, a) = ([0.3, -0.5, 0.9, 0.4], [0.4, -0.3, 0.8, 1.0], [1.0, -2.0, 0.5, 0.1]);
    let mut sink = 0.0;
    let n = allocations(|| {
        for _ in 0..10 {
            compute_all_terms(&model, &mut d, &q, &v);
            plane.terms(&d, &mut t);
            compute_reduced(&model, &d, &t, &part, &v, &mut r);
            compute_coriolis_matrix(&model, &mut d, &q, &v);
            compute_c_lambda(&d, &plane, &part, &mut r);
            sink += rnea(&model, &mut d, &q, &v, &a)[0];
            sink += crba(&model, &mut d, &q)[(0, 0)];
            sink += nonlinear_effects(&model, &mut d, &q, &v)[1];
            sink += compute_gravity(&model, &mut d, &q)[1];
            forward_kinematics(&model, &mut d, &q);
            compute_tool_jacobian(&model, &mut d, &q);
            sink += link_pose(&model, &d, LinkId::clone(&model.link_id("ft_sensor").unwrap())).0.x;
            // Wrong lengths: NaN, still no allocation and no panic.
            compute_all_terms(&model, &mut d, &q[..3], &v);
        }
    });
    assert!(sink.is_finite());
    assert_eq!(n, 0, "evaluation paths allocated {n} times");
}
