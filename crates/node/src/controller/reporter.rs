//! Thread `ros-report`: `/hybrid_smc/state` at `state_rate_hz`, `/diagnostics` at
//! `diagnostics_rate_hz`, and the log lines of the control thread's events (which the
//! control thread itself never formats).
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::Duration;

use control::{Event, NODE_NAME};
use ros2_client::Publisher;

use super::snapshot::{phase_of, Snapshot, Stats};
use crate::handoff::Reader;
use crate::msgs::{self, ControllerState, DiagnosticArray, DiagnosticStatus, KeyValue, MAX_JOINTS};
use crate::rt;
use crate::validate::Reject;

/// Turns events into log lines (state changes always, refusals at a limited rate).
struct EventLog {
    reaction: &'static str,
    limiter: safety::LogLimiter<4>,
}

impl EventLog {
    fn new(p: &control::Params) -> EventLog {
        EventLog { reaction: p.reaction.name(), limiter: safety::LogLimiter::new(5) }
    }

    fn event(&mut self, e: &Event, stats: &Stats) {
        let now = rt::now_ns();
        match *e {
            Event::State { from, to } => match to {
                safety::State::Faulted(f) => tracing::error!(fault = f.name(), reaction = self.reaction, "safety: FAULTED ({}); re-arm on hybrid_smc/rearm needed", f.name()),
                safety::State::Running => tracing::info!(from = from.name(), "safety: running"),
                other => tracing::warn!(from = from.name(), "safety: {}", other.name()),
            },
            Event::Rearm(o) if !o.accepted => {
                if let Some(r) = o.refusal {
                    tracing::warn!(reason = r.name(), "re-arm refused");
                }
            }
            Event::LawRefused(err) => {
                if let Some(k) = self.limiter.allow(0, now) {
                    tracing::warn!(reason = Reject::StepError.name(), count = stats.counters.get(Reject::StepError), suppressed = k, "input rejected: {err}");
                }
            }
            Event::LiveRefused(err) => tracing::warn!("run-time gains refused by the control law: {err}"),
            Event::LiveApplied => tracing::info!("run-time gains applied by the control thread"),
            Event::RampStretched { requested_s, stretched_s } => {
                if let Some(k) = self.limiter.allow(1, now) {
                    tracing::info!(requested_s, stretched_s, suppressed = k, "setpoint ramp stretched by the control thread to keep the ramp-rate limits");
                }
            }
            Event::StartPitch(pitch) => tracing::info!(pitch, "position setpoints keep the start pitch"),
            Event::PublishFailed => {
                if let Some(k) = self.limiter.allow(2, now) {
                    tracing::warn!(
                        count = stats.publish_failures.load(Ordering::Relaxed),
                        suppressed = k,
                        "torque command NOT published: the command writer refused it or blocked past its max_blocking_time; \
                         the drive is not getting this period's torque"
                    );
                }
            }
            Event::Rearm(_) => {}
        }
    }
}

/// Publishes `/hybrid_smc/state` and `/diagnostics`, and logs the control thread's
/// events, until `stop`.
#[allow(clippy::too_many_arguments)]
pub fn reporter(
    state_pub: Publisher<ControllerState>, diag_pub: Publisher<DiagnosticArray>, p: control::Params, n1: usize,
    stop: Arc<AtomicBool>, stats: Arc<Stats>, mut snap: Reader<Snapshot>, events: Receiver<Event>,
) {
    let mut log = EventLog::new(&p);
    let state_period = if p.state_rate > 0.0 { Duration::from_secs_f64(1.0 / p.state_rate) } else { Duration::from_secs(3600) };
    let diag_period_ns = if p.diag_rate > 0.0 { (1e9 / p.diag_rate) as i64 } else { i64::MAX };
    let mut last_diag = rt::now_ns();
    let mut last_publish_failures = 0u64;
    let names: Vec<String> = (0..n1).map(|i| format!("s1[{i}]: eq. (4) WM condition")).collect();
    while !stop.load(Ordering::Relaxed) {
        // polled: the control thread hands snapshots over lock-free (crate::handoff)
        let newer = snap.wait_newer(state_period.max(Duration::from_millis(10)), Duration::from_millis(2));
        while let Ok(e) = events.try_recv() {
            log.event(&e, &stats);
        }
        if let Some(s) = newer.filter(|_| p.state_rate > 0.0) {
            let d = &s.diag;
            let n = d.n.max(s.n);
            let (phase_code, phase_name) = phase_of(&s);
            let msg = ControllerState {
                header: msgs::Header { stamp: msgs::Time::from_secs(s.stamp), frame_id: "world".into() },
                phase: phase_code,
                phase_name,
                s1: d.s1[..d.n1.min(MAX_JOINTS)].to_vec(),
                s2: d.s2,
                force: d.lambda,
                force_setpoint: d.lambda_d,
                tau: d.tau[..n.min(MAX_JOINTS)].to_vec(),
                tau_dot: d.tau_dot[..n.min(MAX_JOINTS)].to_vec(),
                q: s.q[..s.n].to_vec(),
                q1d: d.q1d[..d.n1.min(MAX_JOINTS)].to_vec(),
                tool_position: msgs::Point { x: s.tool[0], y: s.tool[1], z: s.tool[2] },
                position_setpoint: msgs::Point { x: s.target[0], y: s.target[1], z: s.target[2] },
                gain_condition_names: names.clone(),
                gain_conditions_ok: d.gain_condition_holds[..n1.min(MAX_JOINTS)].to_vec(),
                period_error: s.lateness_ns as f64 * 1e-9,
                compute_time: s.compute_ns as f64 * 1e-9,
                measurement_age: s.age_ns as f64 * 1e-9,
                overruns: stats.overruns.load(Ordering::Relaxed),
                rejected_inputs: stats.counters.total(),
                steps: stats.steps.load(Ordering::Relaxed),
            };
            if state_pub.publish(msg).is_err() {
                stats.state_publish_failures.fetch_add(1, Ordering::Relaxed);
            }
        }
        let now = rt::now_ns();
        if now - last_diag >= diag_period_ns {
            last_diag = now;
            let l = stats.lateness.take_window();
            let c = stats.compute.take_window();
            let a = stats.age.take_window();
            let (rss, cpu) = rt::rss_and_cpu();
            let kv = |k: &str, v: String| KeyValue { key: k.into(), value: v };
            let mut values = vec![
                kv("lifecycle", stats.lifecycle.state().label().to_string()),
                kv("steps", stats.steps.load(Ordering::Relaxed).to_string()),
                kv("period_error_p50_us", format!("{:.1}", l.p50_us)),
                kv("period_error_p99_us", format!("{:.1}", l.p99_us)),
                kv("period_error_max_us", format!("{:.1}", l.max_us)),
                kv("compute_p50_us", format!("{:.1}", c.p50_us)),
                kv("compute_p99_us", format!("{:.1}", c.p99_us)),
                kv("compute_max_us", format!("{:.1}", c.max_us)),
                kv("measurement_age_p50_us", format!("{:.1}", a.p50_us)),
                kv("measurement_age_p99_us", format!("{:.1}", a.p99_us)),
                kv("measurement_age_max_us", format!("{:.1}", a.max_us)),
                kv("overruns", stats.overruns.load(Ordering::Relaxed).to_string()),
                kv("rt.scheduling", stats.scheduling.get().cloned().unwrap_or_default()),
                kv("phase_lock.locked", stats.phase_locked.load(Ordering::Relaxed).to_string()),
                kv("phase_lock.error_us", format!("{:.1}", stats.phase_error_ns.load(Ordering::Relaxed) as f64 * 1e-3)),
                kv("rejected_inputs", stats.counters.total().to_string()),
                kv("params.live_applied", stats.live_applied.load(Ordering::Relaxed).to_string()),
                kv("params.live_refused", stats.live_refused.load(Ordering::Relaxed).to_string()),
                kv("events_dropped", stats.events_dropped.load(Ordering::Relaxed).to_string()),
                kv("command_publish_failures", stats.publish_failures.load(Ordering::Relaxed).to_string()),
                kv("state_publish_failures", stats.state_publish_failures.load(Ordering::Relaxed).to_string()),
                kv("diagnostics_publish_failures", stats.diag_publish_failures.load(Ordering::Relaxed).to_string()),
                // logs the /rosout queue was too full to take (crate::rosout)
                kv("rosout_dropped", crate::rosout::dropped().to_string()),
                kv("rss_mb", format!("{rss:.1}")),
                kv("cpu_time_s", format!("{cpu:.2}")),
            ];
            for r in Reject::ALL {
                values.push(kv(&format!("rejected.{}", r.name()), stats.counters.get(r).to_string()));
            }
            // samples RustDDS refused for their size before decoding (crate::dds limits)
            let mut oversize = 0;
            for (k, v) in crate::dds::oversize_refused() {
                oversize += v;
                values.push(kv(&format!("rejected.{k}"), v.to_string()));
            }
            values.push(kv("rejected_oversize", oversize.to_string()));
            // the vendored RustDDS's bounds (vendor/rustdds/HYBRID_SMC_PATCH.md, part 2)
            let b = rustdds::bounds_stats();
            values.push(kv("dds.keep_last_replaced_unacked", b.keep_last_replaced_unacked.to_string()));
            values.push(kv("dds.participants_ignored", b.participants_ignored.to_string()));
            let s = snap.latest();
            let (level, message) = match s.safety.map(|x| x.state) {
                None | Some(safety::State::Inactive) => (1u8, "waiting for joint_states and wrench".to_string()),
                Some(safety::State::Running) => (0u8, "running".to_string()),
                Some(safety::State::Armed) => (1u8, "armed: holding, waiting for a re-arm request (service ~/rearm or topic hybrid_smc/rearm)".to_string()),
                Some(safety::State::ContactLost) => (1u8, "contact lost: holding without force action".to_string()),
                Some(safety::State::Faulted(f)) => {
                    let r = match f {
                        safety::Fault::JointStatesStale | safety::Fault::WrenchStale => p.reaction.name(),
                        _ => "hold",
                    };
                    (2u8, format!("faulted: {} (reaction {r}); re-arm (service ~/rearm or topic hybrid_smc/rearm) with fresh data", f.name()))
                }
                Some(safety::State::Stopped) => (1u8, "stopped".to_string()),
            };
            // torque commands that did not go out since the last report: at least a warning
            let pf = stats.publish_failures.load(Ordering::Relaxed);
            let (level, message) = if pf > last_publish_failures && level < 2 {
                (1u8, format!("{message}; WARNING: {} torque command(s) not published since the last report (writer refused / blocked)", pf - last_publish_failures))
            } else {
                (level, message)
            };
            last_publish_failures = pf;
            if let Some(st) = s.safety {
                values.push(kv("safety.state", st.state.name().to_string()));
                values.push(kv("safety.fault", st.state.fault().map(|f| f.name()).unwrap_or("").to_string()));
                values.push(kv("safety.last_rearm_refusal", st.last_refusal.map(|r| r.name()).unwrap_or("").to_string()));
                values.push(kv("safety.contact_established", st.contact_established.to_string()));
                values.push(kv("safety.joint_age_ms", if st.joint_age_ns == i64::MAX { "inf".into() } else { format!("{:.1}", st.joint_age_ns as f64 * 1e-6) }));
                values.push(kv("safety.wrench_age_ms", if st.wrench_age_ns == i64::MAX { "inf".into() } else { format!("{:.1}", st.wrench_age_ns as f64 * 1e-6) }));
                let rx = stats.stamps.snapshot();
                for ((name, v), (_, r)) in st.counters.iter().zip(rx.iter()) {
                    values.push(kv(&format!("safety.{name}"), (v + r).to_string()));
                }
            }
            let sent = diag_pub.publish(DiagnosticArray {
                header: msgs::Header { stamp: msgs::Time::now(), frame_id: String::new() },
                status: vec![DiagnosticStatus {
                    level,
                    name: format!("{}: control loop", NODE_NAME),
                    message,
                    hardware_id: "hybrid_smc".into(),
                    values,
                }],
            });
            if sent.is_err() {
                stats.diag_publish_failures.fetch_add(1, Ordering::Relaxed);
            }
        }
    }
}

