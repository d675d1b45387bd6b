//! Supervisor::step (and begin/finish, shutdown, the validators and the log limiter)
//! allocate nothing, on every path: nominal, stale, rejection, limit, contact loss,
//! re-arm, law failure. A counting global allocator around each call.
mod common;


use common::*;
use safety::*;

#[global_allocator]
static GLOBAL: alloc_count::Counting = alloc_count::Counting;

use alloc_count::count as allocations;

/// One period through `Supervisor::step` with the closure law, counted.
fn counted_step(r: &mut Rig, law: Option<[f64; 4]>) -> (usize, State, Source) {
    r.now += MS;
    if r.joints_alive {
        r.j_arr = r.now;
    }
    if r.wrench_alive {
        r.w_arr = r.now;
    }
    let (q, v) = (r.q, r.v);
    let input = Input {
        now_ns: r.now,
        joints: Some(Joints { q: &q, v: &v, arrival_ns: r.j_arr }),
        wrench: Some(Wrench { lambda: r.lambda, arrival_ns: r.w_arr }),
    };
    let mut src = Source::None;
    let (sup, model, data) = (&mut r.sup, &r.model, &mut r.data);
    let n = allocations(|| {
        let c = sup.step(model, data, &input, |_, out| match law {
            Some(t) => {
                out.copy_from_slice(&t);
                true
            }
            None => false,
        });
        src = c.source;
    });
    (n, r.sup.state(), src)
}

#[test]
fn every_path_allocates_nothing() {
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1, "the counter works");
    let mut c = cfg();
    c.contact.loss_time_s = 0.002;
    c.contact.regain_time_s = 0.002;
    let mut r = Rig::new(&c);
    let mut seen = std::collections::HashSet::new();
    let mut check = |r: &mut Rig, law: Option<[f64; 4]>, what: &str| {
        let (n, s, src) = counted_step(r, law);
        assert_eq!(n, 0, "{what}: {n} allocations in state {s:?} ({src:?})");
        seen.insert(format!("{s:?}/{src:?}"));
    };
    // nominal, with torque and rate clamps
    for _ in 0..5 {
        check(&mut r, Some([1.0; 4]), "nominal");
    }
    check(&mut r, Some([1e9, -1e9, 1e9, -1e9]), "clamped");
    // law refused: freeze, then LawFailure fault with hold
    for _ in 0..4 {
        check(&mut r, None, "law refused");
    }
    check(&mut r, Some([f64::NAN; 4]), "non-finite law in fault");
    r.sup.request_rearm();
    check(&mut r, Some([1.0; 4]), "rearm");
    // contact established, lost, regained
    for _ in 0..5 {
        check(&mut r, Some([1.0; 4]), "contact");
    }
    r.lambda = 0.0;
    for _ in 0..5 {
        check(&mut r, Some([1.0; 4]), "contact loss");
    }
    r.lambda = 5.0;
    for _ in 0..5 {
        check(&mut r, Some([1.0; 4]), "contact regain");
    }
    // stale: watchdog
    r.joints_alive = false;
    for _ in 0..10 {
        check(&mut r, Some([1.0; 4]), "stale");
    }
    r.sup.request_rearm();
    check(&mut r, Some([1.0; 4]), "rearm refused");
    r.joints_alive = true;
    r.sup.request_rearm();
    check(&mut r, Some([1.0; 4]), "rearm accepted");
    // rejection: invalid joint input
    r.q[0] = f64::NAN;
    check(&mut r, Some([1.0; 4]), "invalid joints");
    r.q[0] = 0.1;
    // limit: position and velocity
    r.q[2] = 2.59;
    check(&mut r, Some([1.0; 4]), "position limit");
    r.q[2] = 0.5;
    r.sup.request_rearm();
    check(&mut r, Some([1.0; 4]), "rearm");
    r.v[1] = 9.0;
    check(&mut r, Some([1.0; 4]), "velocity limit");
    for want in [
        "Running/Law",
        "Running/Freeze",
        "Faulted(LawFailure)/Hold",
        "ContactLost/Hold",
        "Faulted(JointStatesStale)/Hold",
        "Faulted(PositionLimit { joint: 2 })/Hold",
        "Faulted(VelocityLimit { joint: 1 })/Hold",
    ] {
        assert!(seen.contains(want), "path {want} not covered: {seen:?}");
    }

    // shutdown, validators, limiter, counters
    let (sup, model, data) = (&mut r.sup, &r.model, &mut r.data);
    assert_eq!(allocations(|| { std::hint::black_box(sup.shutdown(model, data)); }), 0);
    let lim = c.setpoints;
    let mut guard = StampGuard::new(c.stamps.clone());
    let mut log = CounterLogLimiter::new(5);
    let shared = SharedCounters::default();
    let n = allocations(|| {
        for k in 0..100 {
            let x = k as f64;
            let _ = std::hint::black_box(lim.check_force(0.0, x, 0.1));
            let _ = std::hint::black_box(lim.check_position([0.0, 0.0], [x, -x], 0.1));
            let _ = std::hint::black_box(lim.check_setpoint(10.0, x, [0.0, 0.0], Some([x * 0.01, 0.0]), 0.0));
            let _ = std::hint::black_box(SetpointLimits { ramp_policy: safety::RampPolicy::Refuse, ..lim }.check_setpoint(10.0, x, [0.0, 0.0], Some([0.5, 0.0]), 0.1));
            let _ = std::hint::black_box(guard.check(if k % 7 == 0 { f64::NAN } else { 100.0 - x }, Some(50.0)));
            if let Err(c) = lim.check_force(0.0, f64::NAN, 1.0) {
                shared.bump(c);
                let _ = std::hint::black_box(log.allow_counter(c, k * MS));
            }
            std::hint::black_box(shared.snapshot());
        }
    });
    assert_eq!(n, 0);
}
