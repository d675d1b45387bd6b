//! State machine, reactions and limits of the supervisor, against independent oracles
//! (gravity from arm::compute_gravity directly, hand-computed clamps and timings).
mod common;
use common::*;
use safety::*;

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

#[test]
fn inactive_until_both_streams_then_running_with_one_restart() {
    let mut r = Rig::new(&cfg());
    r.wrench_alive = false;
    let (d, c) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::Inactive);
    assert!(!d.run_law && !c.publish && c.source == Source::None);
    r.wrench_alive = true;
    let (d, c) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::Running);
    assert!(d.run_law && d.restart_law);
    assert!(c.publish && c.source == Source::Law && c.tau() == [1.0; 4]);
    let (d, _) = r.step(Some([1.0; 4]));
    assert!(d.run_law && !d.restart_law, "restart only on entry");
}

#[test]
fn no_auto_arm_waits_armed_holding() {
    let mut c = cfg();
    c.auto_arm = false;
    let mut r = Rig::new(&c);
    let (d, cmd) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::Armed);
    assert!(!d.run_law);
    assert_eq!(cmd.source, Source::Hold);
    assert!(close(cmd.tau(), &gravity(&Q0), 1e-9), "{:?} vs {:?}", cmd.tau(), gravity(&Q0));
    r.sup.request_rearm();
    let (d, _) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::Running);
    assert!(d.restart_law);
    assert_eq!(r.sup.counters().get(Counter::RearmAccepted), 1);
}

#[test]
fn watchdog_trips_after_max_age_holds_and_needs_rearm() {
    let c = cfg(); // 5 periods
    let mut r = Rig::new(&c);
    let g = gravity(&Q0);
    let gl = Some([g[0], g[1], g[2], g[3]]);
    r.run(10, gl);
    r.joints_alive = false;
    // age after k periods = k ms: fresh while ≤ 5 ms
    for k in 1..=5 {
        let (d, _) = r.step(gl);
        assert_eq!(d.state, State::Running, "period {k}");
    }
    let (d, cmd) = r.step(Some([0.0; 4]));
    assert_eq!(d.state, State::Faulted(Fault::JointStatesStale));
    assert!(!d.run_law);
    assert_eq!(cmd.source, Source::Hold);
    // hold at the last q with v = 0: exactly g(q_hold), within the rate limit of the previous
    assert!(close(cmd.tau(), &g, 1e-9));
    assert_eq!(r.sup.counters().get(Counter::WatchdogJointStates), 1);
    // while stale the hold sends g(q_hold) only, even if the last sample was moving
    let mut r2 = Rig::new(&c);
    r2.run(10, gl);
    r2.v = [0.5, -0.5, 0.5, -0.5];
    r2.step(gl);
    r2.joints_alive = false;
    let (d2, c2) = r2.run(30, gl);
    assert!(matches!(d2.state, State::Faulted(Fault::JointStatesStale)));
    assert!(close(c2.tau(), &g, 1e-9), "no PD on a dead stream: {:?}", c2.tau());
    // data come back: still faulted (never a silent resume), hold keeps acting
    r.joints_alive = true;
    r.q[1] += 0.01;
    let (d, cmd) = r.run(20, Some([0.0; 4]));
    assert_eq!(d.state, State::Faulted(Fault::JointStatesStale));
    let kp = r.sup.hold_gains().0[1];
    assert!(kp > 0.0);
    assert!((cmd.tau()[1] - (g[1] - kp * 0.01)).abs() < 1e-6, "PD acts on fresh data: {:?}", cmd.tau());
    // re-arm with fresh data → Running, restart
    r.sup.request_rearm();
    let (d, _) = r.step(Some([0.0; 4]));
    assert_eq!(d.state, State::Running);
    assert!(d.restart_law);
}

#[test]
fn rearm_refused_while_stale_and_reason_reported() {
    let mut r = Rig::new(&cfg());
    r.run(3, Some([0.0; 4]));
    r.wrench_alive = false;
    let (d, _) = r.run(10, Some([0.0; 4]));
    assert_eq!(d.state, State::Faulted(Fault::WrenchStale));
    r.sup.request_rearm();
    let (d, _) = r.step(None);
    assert_eq!(d.state, State::Faulted(Fault::WrenchStale));
    assert_eq!(r.sup.last_refusal(), Some(RearmRefusal::WrenchStale));
    assert_eq!(r.sup.counters().get(Counter::RearmRefused), 1);
    assert_eq!(r.sup.counters().get(Counter::WatchdogWrench), 1);
    assert!(r.sup.counters().get(Counter::StalePeriods) >= 5);
}

#[test]
fn wrench_watch_can_be_disabled() {
    let mut c = cfg();
    c.watchdog.check_wrench = false;
    let mut r = Rig::new(&c);
    r.wrench_alive = false;
    let (d, _) = r.run(20, Some([0.0; 4]));
    assert_eq!(d.state, State::Running);
}

#[test]
fn freeze_and_zero_reactions() {
    let mut c = cfg();
    c.watchdog.reaction = Reaction::FreezeLastTorque;
    let mut r = Rig::new(&c);
    let t = [5.0, -7.0, 3.0, 1.0];
    r.run(5, Some(t));
    r.joints_alive = false;
    let (d, cmd) = r.run(10, Some(t));
    assert!(matches!(d.state, State::Faulted(_)));
    assert_eq!(cmd.source, Source::Freeze);
    assert_eq!(cmd.tau(), t);

    c.watchdog.reaction = Reaction::ZeroTorque;
    let mut r = Rig::new(&c);
    let t = [50.0, -70.0, 30.0, 10.0];
    r.run(5, Some(t));
    r.joints_alive = false;
    r.run(5, Some(t));
    // at the fault, zero is approached at the rate limit: 10 N·m per period (1e4 · 1 ms)
    let (_, cmd) = r.step(None);
    assert_eq!(cmd.source, Source::Zero);
    assert!(close(cmd.tau(), &[40.0, -60.0, 20.0, 0.0], 1e-9), "{:?}", cmd.tau());
    let (_, cmd) = r.run(10, None);
    assert_eq!(cmd.tau(), [0.0; 4]);
}

#[test]
fn torque_and_rate_clamps() {
    let mut c = cfg();
    c.limits.tau_rate_max = vec![1000.0; 4]; // 1 N·m per period
    let mut r = Rig::new(&c);
    let (_, cmd) = r.step(Some([0.0; 4]));
    assert_eq!(cmd.tau(), [0.0; 4]);
    let (_, cmd) = r.step(Some([1e9, -1e9, 0.5, -0.25]));
    assert_eq!(cmd.tau(), [1.0, -1.0, 0.5, -0.25]);
    assert_eq!(r.sup.counters().get(Counter::TorqueRateClamped), 1);
    let (_, cmd) = r.run(500, Some([1e9, -1e9, 1e9, -1e9]));
    // URDF efforts 80, 120, 60, 15
    assert_eq!(cmd.tau(), [80.0, -120.0, 60.0, -15.0]);
    assert!(r.sup.counters().get(Counter::TorqueClamped) >= 400);
    // explicit tau_max overrides the URDF
    let mut c = cfg();
    c.limits.tau_max = vec![1.0, 2.0, 3.0, 4.0];
    let mut r = Rig::new(&c);
    let (_, cmd) = r.step(Some([-9.0, 9.0, -9.0, 9.0]));
    assert_eq!(cmd.tau(), [-1.0, 2.0, -3.0, 4.0]);
}

#[test]
fn set_previous_torque_rate_limits_the_first_command() {
    let mut r = Rig::new(&cfg());
    r.sup.set_previous_torque(&[0.0; 4]);
    let (_, cmd) = r.step(Some([50.0, 0.0, 0.0, 0.0]));
    assert_eq!(cmd.tau(), [10.0, 0.0, 0.0, 0.0]);
    r.sup.set_previous_torque(&[f64::NAN; 4]); // ignored
    r.sup.set_previous_torque(&[0.0; 3]); // ignored
}

#[test]
fn position_limit_safe_stop_holds_inside_and_refuses_rearm_outside() {
    let mut r = Rig::new(&cfg());
    r.run(3, Some([0.0; 4]));
    // elbow upper 2.6, margin 0.05 → trip above 2.55
    r.q[2] = 2.551;
    let (d, cmd) = r.step(Some([0.0; 4]));
    assert_eq!(d.state, State::Faulted(Fault::PositionLimit { joint: 2 }));
    assert_eq!(r.sup.counters().get(Counter::PositionLimit), 1);
    // hold target two margins inside: 2.5
    assert!((r.sup.q_hold()[2] - 2.5).abs() < 1e-12);
    assert_eq!(cmd.source, Source::Hold);
    r.sup.request_rearm();
    let (d, _) = r.step(None);
    assert!(matches!(d.state, State::Faulted(_)));
    assert_eq!(r.sup.last_refusal(), Some(RearmRefusal::PositionLimit { joint: 2 }));
    r.q[2] = 2.5;
    r.sup.request_rearm();
    let (d, _) = r.step(None);
    assert_eq!(d.state, State::Running);
    // lower limit of the base
    r.q[0] = -2.95;
    let (d, _) = r.step(Some([0.0; 4]));
    assert_eq!(d.state, State::Faulted(Fault::PositionLimit { joint: 0 }));
}

#[test]
fn velocity_limit_safe_stop() {
    let mut r = Rig::new(&cfg());
    r.run(3, Some([0.0; 4]));
    r.v[3] = -3.01; // wrist velocity 3.0
    let (d, cmd) = r.step(Some([0.0; 4]));
    assert_eq!(d.state, State::Faulted(Fault::VelocityLimit { joint: 3 }));
    // hold damps: τ3 = g3 − kd·v3 (q = q_hold), within limits
    let kd = r.sup.hold_gains().1[3];
    let g = gravity(&Q0);
    let want = (g[3] + kd * 3.01).min(15.0);
    assert!((cmd.tau()[3] - want).abs() < 1e-9, "{} vs {}", cmd.tau()[3], want);
    let mut c = cfg();
    c.limits.check_joint_limits = false;
    let mut r = Rig::new(&c);
    r.v[3] = -30.0;
    r.q[2] = 2.59;
    let (d, _) = r.run(3, Some([0.0; 4]));
    assert_eq!(d.state, State::Running);
}

#[test]
fn contact_loss_holds_without_force_then_auto_resumes() {
    let mut c = cfg();
    c.contact.loss_time_s = 0.010;
    c.contact.regain_time_s = 0.005;
    let mut r = Rig::new(&c);
    // approach without contact: no loss reported before contact was ever established
    r.lambda = 0.0;
    let (d, _) = r.run(50, Some([1.0; 4]));
    assert_eq!(d.state, State::Running);
    assert!(!r.sup.contact_established());
    r.lambda = 5.0;
    r.run(6, Some([1.0; 4]));
    assert!(r.sup.contact_established());
    // lose contact: 10 ms below threshold
    r.lambda = 0.1;
    let (d, _) = r.run(10, Some([1.0; 4]));
    assert_eq!(d.state, State::Running, "below the loss time");
    let (d, cmd) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::ContactLost);
    assert!(!d.run_law);
    assert_eq!(cmd.source, Source::Hold);
    assert_eq!(r.sup.counters().get(Counter::ContactLost), 1);
    assert!(close(r.sup.q_hold(), &Q0, 0.0));
    // a short touch does not resume
    r.lambda = 5.0;
    r.run(3, Some([1.0; 4]));
    r.lambda = 0.0;
    let (d, _) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::ContactLost);
    r.lambda = 5.0;
    let (d, _) = r.run(5, Some([1.0; 4]));
    assert_eq!(d.state, State::ContactLost);
    let (d, _) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::Running);
    assert!(d.restart_law);
    assert_eq!(r.sup.counters().get(Counter::ContactRegained), 1);
    assert!(r.sup.contact_established());
}

#[test]
fn contact_resume_rearm_needs_request() {
    let mut c = cfg();
    c.contact.resume = ContactResume::Rearm;
    c.contact.loss_time_s = 0.0;
    c.contact.regain_time_s = 0.0;
    let mut r = Rig::new(&c);
    r.run(3, Some([1.0; 4]));
    r.lambda = 0.0;
    let (d, _) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::ContactLost);
    r.lambda = 10.0;
    let (d, _) = r.run(50, Some([1.0; 4]));
    assert_eq!(d.state, State::ContactLost);
    r.sup.request_rearm();
    let (d, _) = r.step(Some([1.0; 4]));
    assert_eq!(d.state, State::Running);
}

#[test]
fn stale_during_contact_lost_faults_and_keeps_the_hold_reference() {
    let mut c = cfg();
    c.contact.loss_time_s = 0.0;
    c.contact.regain_time_s = 0.0;
    let mut r = Rig::new(&c);
    r.run(3, Some([1.0; 4]));
    r.lambda = 0.0;
    r.step(None);
    assert_eq!(r.sup.state(), State::ContactLost);
    let qh: Vec<f64> = r.sup.q_hold().to_vec();
    r.q[0] += 0.2;
    r.joints_alive = false;
    // the moved q arrives once more, then the stream dies
    let (d, _) = r.run(10, None);
    assert_eq!(d.state, State::Faulted(Fault::JointStatesStale));
    assert_eq!(r.sup.q_hold(), &qh[..]);
}

#[test]
fn law_failures_freeze_then_fault() {
    let mut r = Rig::new(&cfg());
    r.run(3, Some([2.0; 4]));
    let (d, cmd) = r.step(None);
    assert_eq!(d.state, State::Running);
    assert_eq!(cmd.source, Source::Freeze);
    assert_eq!(cmd.tau(), [2.0; 4]);
    let (_, cmd) = r.step(Some([f64::NAN, 0.0, 0.0, 0.0]));
    assert_eq!(cmd.source, Source::Freeze);
    // a good one resets the count
    r.step(Some([2.0; 4]));
    r.step(None);
    r.step(None);
    let (_, cmd) = r.step(None);
    assert_eq!(r.sup.state(), State::Faulted(Fault::LawFailure));
    assert_eq!(cmd.source, Source::Hold);
    assert_eq!(r.sup.counters().get(Counter::LawRejected), 5);
    assert_eq!(r.sup.counters().get(Counter::LawFault), 1);
    // wrong length is refused too
    let mut r = Rig::new(&cfg());
    r.step(Some([2.0; 4]));
    let d = r.sup.begin(&Input { now_ns: r.now, joints: None, wrench: None });
    assert!(d.run_law);
    let c = r.finish(Some(&[1.0, 2.0, 3.0]));
    assert_eq!(c.source, Source::Freeze);
}

#[test]
fn invalid_supervisor_inputs_are_counted_and_ignored() {
    let mut r = Rig::new(&cfg());
    r.run(3, Some([0.0; 4]));
    let now = r.now + MS;
    let bad_q = [f64::NAN, 0.0, 0.0, 0.0];
    let d = r.sup.begin(&Input {
        now_ns: now,
        joints: Some(Joints { q: &bad_q, v: &V0, arrival_ns: now }),
        wrench: Some(Wrench { lambda: f64::INFINITY, arrival_ns: now }),
    });
    assert_eq!(d.state, State::Running);
    assert_eq!(r.sup.counters().get(Counter::JointInputInvalid), 1);
    assert_eq!(r.sup.counters().get(Counter::WrenchInputInvalid), 1);
    let short = [0.0; 2];
    r.sup.begin(&Input { now_ns: now, joints: Some(Joints { q: &short, v: &short, arrival_ns: now }), wrench: None });
    assert_eq!(r.sup.counters().get(Counter::JointInputInvalid), 2);
    // only invalid samples for longer than the watchdog age → stale fault
    for k in 0..10 {
        let t = now + k * MS;
        r.sup.begin(&Input { now_ns: t, joints: Some(Joints { q: &bad_q, v: &V0, arrival_ns: t }), wrench: Some(Wrench { lambda: 1.0, arrival_ns: t }) });
        r.finish(Some(&[0.0; 4]));
    }
    assert_eq!(r.sup.state(), State::Faulted(Fault::JointStatesStale));
}

#[test]
fn shutdown_commands() {
    // never commanded → nothing to send
    let mut r = Rig::new(&cfg());
    assert!(!r.shutdown().publish);
    let mut r = Rig::new(&cfg());
    r.run(3, Some([3.0; 4]));
    let c = r.shutdown();
    assert!(c.publish);
    assert!(close(c.tau(), &gravity(&Q0), 1e-9));
    assert_eq!(r.sup.state(), State::Stopped);
    let (d, c2) = r.step(Some([9.0; 4]));
    assert!(!d.run_law);
    assert_eq!(c2.tau(), c.tau(), "stays on the final command");
    r.sup.request_rearm();
    r.step(None);
    assert_eq!(r.sup.state(), State::Stopped);
    assert_eq!(r.sup.last_refusal(), Some(RearmRefusal::NotArmable));
    for (s, expect) in [(ShutdownCommand::Zero, [0.0; 4]), (ShutdownCommand::FreezeLastTorque, [3.0; 4])] {
        let mut c = cfg();
        c.shutdown = s;
        let mut r = Rig::new(&c);
        r.run(3, Some([3.0; 4]));
        assert_eq!(r.shutdown().tau(), expect);
    }
}

#[test]
fn step_closure_matches_two_phase() {
    let mut r = Rig::new(&cfg());
    let mut restarts = 0;
    for k in 0..20 {
        r.now += MS;
        let input = Input {
            now_ns: r.now,
            joints: Some(Joints { q: &r.q, v: &r.v, arrival_ns: r.now }),
            wrench: Some(Wrench { lambda: 1.0, arrival_ns: r.now }),
        };
        let c = r.sup.step(&r.model, &mut r.data, &input, |restart, out| {
            restarts += restart as i32;
            out.fill(k as f64 * 0.1);
            true
        });
        assert_eq!(c.tau()[0], k as f64 * 0.1);
    }
    assert_eq!(restarts, 1);
}

#[test]
fn config_errors_name_key_and_need() {
    // what the supervisor itself refuses (the ranges are the parameter table's, crate
    // `control`): lengths per joint, non-finite values
    let m = model();
    let mut c = cfg();
    c.watchdog.max_age_periods = f64::NAN;
    let e = Supervisor::new(&c, &m).err().unwrap();
    assert_eq!(e.key, "watchdog.max_age_periods");
    let mut c = cfg();
    c.hold.kp = vec![1.0; 3];
    let e = Supervisor::new(&c, &m).err().unwrap();
    assert_eq!(e.key, "hold.kp");
    assert!(e.allowed.contains("exactly 4"), "{e}");
    let mut c = cfg();
    c.limits.tau_max = vec![1.0, f64::NAN, 1.0, 1.0];
    assert_eq!(Supervisor::new(&c, &m).err().unwrap().key, "limits.tau_max[1]");
    assert!(cfg().validate(4).is_ok());
}

#[test]
fn state_codes_and_names_are_distinct() {
    let all = [
        State::Inactive,
        State::Armed,
        State::Running,
        State::ContactLost,
        State::Faulted(Fault::LawFailure),
        State::Stopped,
    ];
    for (i, s) in all.iter().enumerate() {
        assert_eq!(s.code() as usize, i);
    }
    let mut names: Vec<_> = all.iter().map(|s| s.name()).collect();
    names.dedup();
    assert_eq!(names.len(), 6);
}

/// Issue 11: a torque the writer does not take is counted; a run of failures for
/// `watchdog.publish_fail_time` (default 0.05 s, ≥ 2 periods) latches
/// command_publish_failed (hold), which only a re-arm ends; one success ends a run.
#[test]
fn publish_failures_latch_command_publish_failed_after_the_configured_time() {
    let c = cfg();
    assert_eq!(c.watchdog.publish_fail_time_s, 0.05, "the table's default");
    let mut r = Rig::new(&c);
    let g = gravity(&Q0);
    let gl = Some([g[0], g[1], g[2], g[3]]);
    r.run(10, gl);
    // failures for 40 ms, then one success: no fault, every failure counted
    for _ in 0..40 {
        r.step(gl);
        assert!(!r.sup.publish_result(false, r.now));
    }
    r.step(gl);
    r.sup.publish_result(true, r.now);
    assert_eq!(r.sup.state(), State::Running);
    assert_eq!(r.sup.counters().get(Counter::PublishFailures), 40);
    // a new run: faults once 50 ms of failures have passed (51st failed period)
    let mut faulted_at = None;
    for k in 0..60 {
        let (d, _) = r.step(gl);
        if d.state != State::Running {
            faulted_at.get_or_insert(k);
            continue;
        }
        if r.sup.publish_result(false, r.now) {
            faulted_at = Some(k);
        }
    }
    assert_eq!(faulted_at, Some(50));
    assert_eq!(r.sup.state(), State::Faulted(Fault::CommandPublishFailed));
    assert_eq!(Fault::CommandPublishFailed.name(), "command_publish_failed");
    assert_eq!(r.sup.counters().get(Counter::WatchdogPublish), 1);
    // the reaction is the hold, from the next period on
    let (_, cmd) = r.step(gl);
    assert_eq!(cmd.source, Source::Hold);
    // publishing works again: still latched, a re-arm with fresh data resumes
    r.sup.publish_result(true, r.now);
    let (d, _) = r.run(5, gl);
    assert_eq!(d.state, State::Faulted(Fault::CommandPublishFailed));
    r.sup.request_rearm();
    let (d, _) = r.step(gl);
    assert_eq!(d.state, State::Running);

    // a single failed period never faults, even with publish_fail_time 0
    let mut c0 = cfg();
    c0.watchdog.publish_fail_time_s = 0.0;
    let mut r0 = Rig::new(&c0);
    r0.run(10, gl);
    r0.step(gl);
    assert!(!r0.sup.publish_result(false, r0.now));
    r0.step(gl);
    assert!(r0.sup.publish_result(false, r0.now), "the second failed period in a row");
}
