//! The supervisor's state machine, usable alone: watchdog (stale joint states / wrench
//! → latched fault), URDF joint position/velocity limits (safe stop), contact loss
//! (λ below a threshold → hold without force action, auto-resume), explicit re-arm, and
//! the law-failure count. It decides the state and where a hold must be captured; the
//! torques are the hold law's and the limiter's ([`crate::Supervisor`] composes them).
//! See [`State`] for the transitions. Allocation-free, never panics.
use arm::{Model, MAX_DOF};

use crate::config::{ContactResume, SafetyConfig};
use crate::counters::{Counter, Counters};
use crate::types::{Decision, Fault, Input, RearmRefusal, State};

const NONE: i64 = i64::MIN;

/// A hold the state machine asks for: capture the newest q (pulled inside the joint
/// limits when `inside_limits`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capture {
    pub inside_limits: bool,
}

/// The state machine and the newest valid sample it judged.
#[derive(Debug, Clone)]
pub struct StateMachine {
    n: usize,
    max_age_ns: i64,
    check_wrench: bool,
    auto_arm: bool,
    check_limits: bool,
    q_lo: [f64; MAX_DOF],
    q_hi: [f64; MAX_DOF],
    v_max: [f64; MAX_DOF],
    contact_enabled: bool,
    contact_thr: f64,
    loss_ns: i64,
    regain_ns: i64,
    resume: ContactResume,
    law_failures_to_fault: u32,
    publish_fail_ns: i64,

    pub(crate) state: State,
    pub(crate) counters: Counters,
    q: [f64; MAX_DOF],
    v: [f64; MAX_DOF],
    have_q: bool,
    joint_arrival: i64,
    lambda: f64,
    wrench_arrival: i64,
    joint_age: i64,
    wrench_age: i64,
    established: bool,
    above_since: i64,
    below_since: i64,
    law_failures: u32,
    rearm_pending: bool,
    last_refusal: Option<RearmRefusal>,
    decision: Decision,
    capture: Option<Capture>,
    faulted_now: bool,
    /// First failed publish of the current run of failures (NONE: the last one went out).
    publish_fail_since: i64,
    publish_fail_run: u32,
}

impl StateMachine {
    /// For `model` (joint limits) and `cfg` (validated by the caller).
    pub fn new(cfg: &SafetyConfig, model: &Model) -> StateMachine {
        let n = model.nv().min(MAX_DOF);
        let mut s = StateMachine {
            n,
            max_age_ns: cfg.max_age_ns().max(1),
            check_wrench: cfg.watchdog.check_wrench,
            auto_arm: cfg.auto_arm,
            check_limits: cfg.limits.check_joint_limits,
            q_lo: [f64::NEG_INFINITY; MAX_DOF],
            q_hi: [f64::INFINITY; MAX_DOF],
            v_max: [f64::INFINITY; MAX_DOF],
            contact_enabled: cfg.contact.enabled,
            contact_thr: cfg.contact.threshold_n,
            loss_ns: (cfg.contact.loss_time_s * 1e9) as i64,
            regain_ns: (cfg.contact.regain_time_s * 1e9) as i64,
            resume: cfg.contact.resume,
            law_failures_to_fault: cfg.limits.law_failures_to_fault.max(1),
            publish_fail_ns: (cfg.watchdog.publish_fail_time_s * 1e9).round() as i64,
            state: State::Inactive,
            counters: Counters::default(),
            q: [0.0; MAX_DOF],
            v: [0.0; MAX_DOF],
            have_q: false,
            joint_arrival: NONE,
            lambda: 0.0,
            wrench_arrival: NONE,
            joint_age: i64::MAX,
            wrench_age: i64::MAX,
            established: false,
            above_since: NONE,
            below_since: NONE,
            law_failures: 0,
            rearm_pending: false,
            last_refusal: None,
            decision: Decision { run_law: false, restart_law: false, state: State::Inactive },
            capture: None,
            faulted_now: false,
            publish_fail_since: NONE,
            publish_fail_run: 0,
        };
        let m = cfg.limits.position_margin;
        for (i, l) in model.joint_limits().iter().enumerate().take(n) {
            if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower {
                s.q_lo[i] = l.lower + m;
                s.q_hi[i] = l.upper - m;
            }
            if l.velocity.is_finite() && l.velocity > 0.0 {
                s.v_max[i] = cfg.limits.velocity_factor * l.velocity;
            }
        }
        s
    }

    pub fn state(&self) -> State {
        self.state
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    pub fn last_refusal(&self) -> Option<RearmRefusal> {
        self.last_refusal
    }
    pub fn contact_established(&self) -> bool {
        self.established
    }
    /// The newest valid joint sample.
    pub fn q(&self) -> &[f64] {
        &self.q[..self.n]
    }
    pub fn v(&self) -> &[f64] {
        &self.v[..self.n]
    }
    pub fn have_q(&self) -> bool {
        self.have_q
    }
    /// Ages of the newest joint state / wrench at the last `begin` (ns; i64::MAX = none).
    pub fn ages(&self) -> (i64, i64) {
        (self.joint_age, self.wrench_age)
    }
    /// The newest joint sample is fresh (feedback is meaningful).
    pub fn joints_fresh(&self) -> bool {
        self.fresh(self.joint_age)
    }
    /// The hold the last transition asked for (taken once).
    pub fn take_capture(&mut self) -> Option<Capture> {
        self.capture.take()
    }
    /// Did the last call latch a fault (taken once)?
    pub fn take_faulted(&mut self) -> bool {
        std::mem::take(&mut self.faulted_now)
    }

    /// Asks to (re-)arm; decided at the next [`StateMachine::begin`].
    pub fn request_rearm(&mut self) {
        self.rearm_pending = true;
    }

    fn age(now: i64, arrival: i64) -> i64 {
        if arrival == NONE {
            i64::MAX
        } else {
            now.saturating_sub(arrival)
        }
    }

    fn fresh(&self, age: i64) -> bool {
        // a large negative age is an inconsistent clock: not fresh either
        age <= self.max_age_ns && age >= -self.max_age_ns
    }

    /// First violated joint limit at the newest sample.
    fn limit_violation(&self) -> Option<Fault> {
        if !self.check_limits {
            return None;
        }
        if let Some(i) = (0..self.n).find(|&i| !(self.q[i] >= self.q_lo[i] && self.q[i] <= self.q_hi[i])) {
            return Some(Fault::PositionLimit { joint: i as u8 });
        }
        (0..self.n).find(|&i| !(self.v[i].abs() <= self.v_max[i])).map(|i| Fault::VelocityLimit { joint: i as u8 })
    }

    /// Latches `f` (not over a fault or a stop): counted, hold captured (a position
    /// limit pulls it inside; Armed and ContactLost keep theirs).
    pub(crate) fn fault(&mut self, f: Fault) {
        if matches!(self.state, State::Faulted(_) | State::Stopped) {
            return;
        }
        self.counters.bump(match f {
            Fault::JointStatesStale => Counter::WatchdogJointStates,
            Fault::WrenchStale => Counter::WatchdogWrench,
            Fault::PositionLimit { .. } => Counter::PositionLimit,
            Fault::VelocityLimit { .. } => Counter::VelocityLimit,
            Fault::LawFailure => Counter::LawFault,
            Fault::CommandPublishFailed => Counter::WatchdogPublish,
        });
        let keep = matches!(self.state, State::ContactLost | State::Armed);
        self.capture = match f {
            Fault::PositionLimit { .. } => Some(Capture { inside_limits: true }),
            _ if keep => None,
            _ => Some(Capture { inside_limits: false }),
        };
        self.faulted_now = true;
        self.state = State::Faulted(f);
    }

    fn enter_running(&mut self, contact_established: bool) {
        self.state = State::Running;
        self.decision.restart_law = true;
        self.law_failures = 0;
        self.established = contact_established;
        self.above_since = NONE;
        self.below_since = NONE;
    }

    fn refusal(&self, j_fresh: bool, w_fresh: bool) -> Option<RearmRefusal> {
        if !j_fresh {
            return Some(RearmRefusal::JointStatesStale);
        }
        if !w_fresh {
            return Some(RearmRefusal::WrenchStale);
        }
        match self.limit_violation() {
            Some(Fault::PositionLimit { joint }) => Some(RearmRefusal::PositionLimit { joint }),
            Some(Fault::VelocityLimit { joint }) => Some(RearmRefusal::VelocityLimit { joint }),
            _ => None,
        }
    }

    /// Contact timers; returns (contact held for regain time, contact absent for loss time).
    fn contact_update(&mut self, now: i64) -> (bool, bool) {
        if self.lambda >= self.contact_thr {
            self.below_since = NONE;
            if self.above_since == NONE {
                self.above_since = now;
            }
            (now.saturating_sub(self.above_since) >= self.regain_ns, false)
        } else {
            self.above_since = NONE;
            if self.below_since == NONE {
                self.below_since = now;
            }
            (false, now.saturating_sub(self.below_since) >= self.loss_ns)
        }
    }

    /// Takes the newest samples, advances the state machine, and says whether to step
    /// the law.
    pub fn begin(&mut self, input: &Input) -> Decision {
        let n = self.n;
        let now = input.now_ns;
        self.decision.restart_law = false;
        if let Some(j) = input.joints {
            let ok = j.q.len() == n && j.v.len() == n && j.q.iter().chain(j.v.iter()).all(|x| x.is_finite());
            if ok {
                self.q[..n].copy_from_slice(j.q);
                self.v[..n].copy_from_slice(j.v);
                self.have_q = true;
                self.joint_arrival = j.arrival_ns;
            } else {
                self.counters.bump(Counter::JointInputInvalid);
            }
        }
        if let Some(w) = input.wrench {
            if w.lambda.is_finite() {
                self.lambda = w.lambda;
                self.wrench_arrival = w.arrival_ns;
            } else {
                self.counters.bump(Counter::WrenchInputInvalid);
            }
        }
        self.joint_age = Self::age(now, self.joint_arrival);
        self.wrench_age = Self::age(now, self.wrench_arrival);
        let j_fresh = self.have_q && self.fresh(self.joint_age);
        let w_fresh = !self.check_wrench || self.fresh(self.wrench_age);
        if (!j_fresh || !w_fresh) && !matches!(self.state, State::Inactive | State::Stopped) {
            self.counters.bump(Counter::StalePeriods);
        }

        match self.state {
            State::Stopped | State::Faulted(_) => {}
            State::Inactive => {
                if j_fresh && w_fresh {
                    if self.auto_arm {
                        self.enter_running(false);
                    } else {
                        self.capture = Some(Capture { inside_limits: true });
                        self.state = State::Armed;
                    }
                }
            }
            State::Running | State::ContactLost | State::Armed => {
                if !j_fresh {
                    self.fault(Fault::JointStatesStale);
                } else if !w_fresh {
                    self.fault(Fault::WrenchStale);
                } else if let Some(f) = self.limit_violation() {
                    self.fault(f);
                } else if self.contact_enabled && self.state != State::Armed {
                    let (held, lost) = self.contact_update(now);
                    if self.state == State::Running {
                        if held {
                            self.established = true;
                        }
                        if lost && self.established {
                            self.counters.bump(Counter::ContactLost);
                            self.capture = Some(Capture { inside_limits: false });
                            self.established = false;
                            self.state = State::ContactLost;
                        }
                    } else if held && self.resume == ContactResume::Auto {
                        self.counters.bump(Counter::ContactRegained);
                        self.enter_running(true);
                    }
                }
            }
        }

        if self.rearm_pending {
            self.rearm_pending = false;
            match self.state {
                State::Running => {}
                State::Faulted(_) | State::Armed | State::ContactLost => match self.refusal(j_fresh, w_fresh) {
                    None => {
                        self.counters.bump(Counter::RearmAccepted);
                        self.last_refusal = None;
                        self.enter_running(false);
                    }
                    Some(r) => {
                        self.counters.bump(Counter::RearmRefused);
                        self.last_refusal = Some(r);
                    }
                },
                State::Inactive | State::Stopped => {
                    self.counters.bump(Counter::RearmRefused);
                    self.last_refusal = Some(RearmRefusal::NotArmable);
                }
            }
        }
        self.decision.run_law = self.state == State::Running;
        self.decision.state = self.state;
        self.decision
    }

    /// Whether this period's decision lets the law run.
    pub fn run_law(&self) -> bool {
        self.decision.run_law
    }

    /// The law gave a usable torque this period.
    pub fn law_ok(&mut self) {
        self.law_failures = 0;
    }

    /// The law gave none (refused, wrong length, non-finite): counted; after
    /// `law_failures_to_fault` in a row, the law_failure fault. Returns whether it faulted.
    pub fn law_failed(&mut self) -> bool {
        self.counters.bump(Counter::LawRejected);
        self.law_failures = self.law_failures.saturating_add(1);
        if self.law_failures >= self.law_failures_to_fault {
            self.fault(Fault::LawFailure);
            true
        } else {
            false
        }
    }

    /// Whether the command of this period went out (`ok`) at `now_ns`. A failure is
    /// counted (`command_publish_failures`); failures in every period for
    /// `publish_fail_time` and in at least two periods latch
    /// [`Fault::CommandPublishFailed`]. One that went out ends the run. Returns whether
    /// it faulted now.
    pub fn publish_result(&mut self, ok: bool, now_ns: i64) -> bool {
        if ok {
            self.publish_fail_since = NONE;
            self.publish_fail_run = 0;
            return false;
        }
        self.counters.bump(Counter::PublishFailures);
        if self.publish_fail_since == NONE {
            self.publish_fail_since = now_ns;
        }
        self.publish_fail_run = self.publish_fail_run.saturating_add(1);
        let long = now_ns.saturating_sub(self.publish_fail_since) >= self.publish_fail_ns;
        if long && self.publish_fail_run >= 2 && matches!(self.state, State::Running | State::ContactLost | State::Armed) {
            self.fault(Fault::CommandPublishFailed);
            true
        } else {
            false
        }
    }

    /// Back to `Inactive` after a stop (lifecycle activate): waits for fresh data again,
    /// with no pending re-arm and no latched fault; the counters are kept.
    pub fn restart(&mut self) {
        self.state = State::Inactive;
        self.decision = Decision { run_law: false, restart_law: false, state: State::Inactive };
        self.rearm_pending = false;
        self.capture = None;
        self.faulted_now = false;
        self.law_failures = 0;
        self.established = false;
        self.above_since = NONE;
        self.below_since = NONE;
        self.publish_fail_since = NONE;
        self.publish_fail_run = 0;
    }

    /// Stopped (shutdown, or lifecycle deactivate: then [`StateMachine::restart`]).
    pub fn stop(&mut self) {
        self.counters.bump(Counter::Shutdown);
        self.state = State::Stopped;
        self.decision = Decision { run_law: false, restart_law: false, state: State::Stopped };
    }
}
