//! Proves that the per-sample steps allocate nothing: a counting global allocator wraps
//! the system allocator, and the count must not move across many steps of every law
//! (including non-finite inputs and bad periods).

use smc::{
    Channel, FirstOrderParams, LawConfig, MultiLaw, ObserverParams, SingularPointDetector,
    SlidingLaw, Suboptimal, SuboptimalParams, SuperTwistingParams, MAX_CHANNELS,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;
thread_local! {
    // per thread: the test harness's other threads may allocate meanwhile
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn count() -> usize {
    ALLOCS.with(|c| c.get())
}

fn bump() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn inputs(k: usize) -> f64 {
    match k % 97 {
        13 => f64::NAN,
        29 => f64::INFINITY,
        41 => f64::NEG_INFINITY,
        _ => ((k as f64) * 0.013).sin() * 10f64.powi(-((k % 5) as i32)),
    }
}

#[test]
fn the_counter_counts() {
    let before = count();
    let v: Vec<u8> = Vec::with_capacity(16);
    std::hint::black_box(&v);
    assert!(count() > before);
}

#[test]
fn steps_allocate_nothing() {
    let alg = SuboptimalParams::new(20.0, 2.0, 0.6).with_guard(1e-6);
    let cfgs = [
        LawConfig::SecondOrder(alg),
        LawConfig::Observer(ObserverParams { alg, p: 5.0, gamma: 2.0, cz: 10.0 }),
        LawConfig::FirstOrder(FirstOrderParams { k: 5.0, phi: 0.0 }),
        LawConfig::FirstOrder(FirstOrderParams { k: 5.0, phi: 1e-3 }),
        LawConfig::SuperTwisting(SuperTwistingParams { k1: 3.0, k2: 10.0, integral_limit: Some(50.0) }),
        LawConfig::SecondOrder(SuboptimalParams::new(1.0, 1.5, 0.5)),
        LawConfig::SuperTwisting(SuperTwistingParams::new(3.0, 10.0)),
        LawConfig::Observer(ObserverParams { alg, p: 0.0, gamma: 1.0, cz: 1.0 }),
    ];
    assert_eq!(cfgs.len(), MAX_CHANNELS);
    // construction may allocate (it does not, but that is allowed); steps may not
    let mut multi = MultiLaw::new(&cfgs).unwrap();
    let mut single = Suboptimal::new(alg).unwrap();
    let mut ch = Channel::new(&cfgs[1]).unwrap();
    let mut det = SingularPointDetector::exact();
    let mut out = [0.0; MAX_CHANNELS];
    let mut acc = 0.0;

    let before = count();
    for k in 0..200_000 {
        let x = inputs(k);
        let s = [x, -x, 0.5 * x, x, x, -x, x, 0.1 * x];
        let dt = if k % 1000 == 7 { f64::NAN } else { 1e-3 };
        let r = multi.step(&s, dt, &mut out);
        acc += out.iter().sum::<f64>() + r.extremum_mask as f64;
        acc += single.step(x);
        acc += ch.control(x, dt);
        acc += det.update(x).map_or(0.0, |m| m.value);
        if k % 50_000 == 0 {
            multi.reset();
        }
    }
    let mid = count();
    // short slices are reported, not allocated around
    let r = multi.step(&[1.0], 1e-3, &mut out[..3]);
    let after = count();
    assert!(r.length_mismatch);
    assert!(acc.is_finite());
    assert_eq!(mid - before, 0, "loop allocated");
    assert_eq!(after - before, 0, "steps allocated {} times", after - before);
}
