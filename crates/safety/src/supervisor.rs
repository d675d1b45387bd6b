//! The per-period safety supervisor: watchdog, joint limits, contact loss, re-arm,
//! torque and torque-rate limits, and the final command on shutdown.
//!
//! Call order each control period (see the crate docs for the state machine):
//! [`Supervisor::begin`] with the newest validated samples → if
//! [`Decision::run_law`], step the control law → [`Supervisor::finish`] with its
//! torque → publish [`Command::tau`] if [`Command::publish`]. [`Supervisor::step`] does
//! the three with a closure. Everything here is allocation-free and never panics
//! (inputs of the wrong length or with NaN/Inf are refused and counted).
use arm::{Data, Model};

use crate::config::{ConfigError, ContactResume, Reaction, SafetyConfig, ShutdownCommand};
use crate::counters::{Counter, Counters};

/// Largest number of joints (same as `node::msgs::MAX_JOINTS`, `hybrid::MAX_DOF`).
pub const MAX_JOINTS: usize = 8;

/// Why the supervisor latched a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The newest joint state is older than the watchdog age (or none ever arrived).
    JointStatesStale,
    /// The newest wrench is older than the watchdog age.
    WrenchStale,
    /// Joint `joint` (model index) beyond its URDF position limit minus the margin.
    PositionLimit { joint: u8 },
    /// Joint `joint` faster than velocity_factor × its URDF velocity limit.
    VelocityLimit { joint: u8 },
    /// `law_failures_to_fault` consecutive periods without a usable law torque.
    LawFailure,
}

impl Fault {
    pub const fn name(self) -> &'static str {
        match self {
            Fault::JointStatesStale => "joint_states_stale",
            Fault::WrenchStale => "wrench_stale",
            Fault::PositionLimit { .. } => "joint_position_limit",
            Fault::VelocityLimit { .. } => "joint_velocity_limit",
            Fault::LawFailure => "law_failure",
        }
    }
}

/// Supervisor state.
///
/// | state | torque sent | leaves by |
/// |---|---|---|
/// | `Inactive` | nothing | fresh joint states (and wrench) → `Running` (`auto_arm`) or `Armed` |
/// | `Armed` | Hold at the q of arming | re-arm request with fresh data within limits → `Running` |
/// | `Running` | the law's torque (limited) | stale data / limit / law failure → `Faulted`; contact loss → `ContactLost` |
/// | `ContactLost` | Hold at the q where contact was lost (no force action) | contact back for `regain_time_s` → `Running` (`resume: auto`), or a re-arm request; stale/limit → `Faulted` |
/// | `Faulted(f)` | the reaction of `f` (watchdog: configured; limits, law: Hold) | re-arm request with fresh data within limits → `Running` (never by itself) |
/// | `Stopped` | the shutdown command | never (process exits) |
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Inactive,
    Armed,
    Running,
    ContactLost,
    Faulted(Fault),
    Stopped,
}

impl State {
    /// Stable numeric code (for `/hybrid_smc/state`, `/diagnostics`).
    pub const fn code(self) -> u8 {
        match self {
            State::Inactive => 0,
            State::Armed => 1,
            State::Running => 2,
            State::ContactLost => 3,
            State::Faulted(_) => 4,
            State::Stopped => 5,
        }
    }
    pub const fn name(self) -> &'static str {
        match self {
            State::Inactive => "inactive",
            State::Armed => "armed",
            State::Running => "running",
            State::ContactLost => "contact_lost",
            State::Faulted(_) => "faulted",
            State::Stopped => "stopped",
        }
    }
    pub const fn fault(self) -> Option<Fault> {
        match self {
            State::Faulted(f) => Some(f),
            _ => None,
        }
    }
}

/// Where the torque of a [`Command`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Nothing to send (Inactive).
    None,
    /// The control law.
    Law,
    /// The previous torque repeated (one refused law output, or FreezeLastTorque).
    Freeze,
    /// Gravity-compensated joint position hold.
    Hold,
    /// Zero torque.
    Zero,
    /// The final shutdown command.
    Shutdown,
}

/// The newest validated joint sample (model joint order).
#[derive(Debug, Clone, Copy)]
pub struct Joints<'a> {
    pub q: &'a [f64],
    pub v: &'a [f64],
    /// Monotonic arrival time (ns), the same clock as [`Input::now_ns`].
    pub arrival_ns: i64,
}

/// The newest validated wrench, as λ along the plane normal (N, > 0 pressing).
#[derive(Debug, Clone, Copy)]
pub struct Wrench {
    pub lambda: f64,
    pub arrival_ns: i64,
}

/// What the supervisor sees each period.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Monotonic now (ns).
    pub now_ns: i64,
    /// `None` until a first sample arrived.
    pub joints: Option<Joints<'a>>,
    pub wrench: Option<Wrench>,
}

/// The result of [`Supervisor::begin`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decision {
    /// Step the control law this period (only in `Running`).
    pub run_law: bool,
    /// First law step after (re)entering `Running`: re-initialise the law (bumpless
    /// start, e.g. `hybrid::Controller::start`) before stepping it.
    pub restart_law: bool,
    pub state: State,
}

/// The torque to send this period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub tau: [f64; MAX_JOINTS],
    pub n: usize,
    pub publish: bool,
    pub source: Source,
}

impl Command {
    pub fn tau(&self) -> &[f64] {
        &self.tau[..self.n]
    }
}

/// Why the last re-arm request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RearmRefusal {
    JointStatesStale,
    WrenchStale,
    PositionLimit { joint: u8 },
    VelocityLimit { joint: u8 },
    /// Inactive (no data yet) or Stopped.
    NotArmable,
}

impl RearmRefusal {
    pub const fn name(self) -> &'static str {
        match self {
            RearmRefusal::JointStatesStale => "joint_states_stale",
            RearmRefusal::WrenchStale => "wrench_stale",
            RearmRefusal::PositionLimit { .. } => "joint_position_limit",
            RearmRefusal::VelocityLimit { .. } => "joint_velocity_limit",
            RearmRefusal::NotArmable => "not_armable",
        }
    }
}

/// A `Copy` summary for the reporting thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    pub state: State,
    pub counters: Counters,
    pub contact_established: bool,
    pub last_refusal: Option<RearmRefusal>,
    pub q_hold: [f64; MAX_JOINTS],
    pub n: usize,
    /// Age of the newest joint state / wrench at the last `begin` (ns; i64::MAX = none).
    pub joint_age_ns: i64,
    pub wrench_age_ns: i64,
}

const NONE: i64 = i64::MIN;

/// The safety supervisor (one per controller, owned by the control thread).
pub struct Supervisor {
    n: usize,
    max_age_ns: i64,
    check_wrench: bool,
    auto_arm: bool,
    reaction: Reaction,
    shutdown: ShutdownCommand,
    kp: [f64; MAX_JOINTS],
    kd: [f64; MAX_JOINTS],
    tau_max: [f64; MAX_JOINTS],
    rate_step: [f64; MAX_JOINTS],
    check_limits: bool,
    q_lo: [f64; MAX_JOINTS],
    q_hi: [f64; MAX_JOINTS],
    hold_lo: [f64; MAX_JOINTS],
    hold_hi: [f64; MAX_JOINTS],
    v_max: [f64; MAX_JOINTS],
    contact_enabled: bool,
    contact_thr: f64,
    loss_ns: i64,
    regain_ns: i64,
    resume: ContactResume,
    law_failures_to_fault: u32,

    model: Model,
    data: Data,

    state: State,
    counters: Counters,
    q: [f64; MAX_JOINTS],
    v: [f64; MAX_JOINTS],
    have_q: bool,
    joint_arrival: i64,
    lambda: f64,
    wrench_arrival: i64,
    joint_age: i64,
    wrench_age: i64,
    q_hold: [f64; MAX_JOINTS],
    freeze: [f64; MAX_JOINTS],
    prev: [f64; MAX_JOINTS],
    have_prev: bool,
    established: bool,
    above_since: i64,
    below_since: i64,
    law_failures: u32,
    rearm_pending: bool,
    last_refusal: Option<RearmRefusal>,
    decision: Decision,
    cmd: Command,
}

impl Supervisor {
    /// Builds the supervisor for the nominal `model`; validates `cfg` against it.
    pub fn new(cfg: &SafetyConfig, model: &Model) -> Result<Supervisor, ConfigError> {
        let n = model.nv();
        if n == 0 || n > MAX_JOINTS {
            return Err(ConfigError {
                key: "urdf".into(),
                value: format!("{n} joints"),
                allowed: format!("1..={MAX_JOINTS} actuated joints"),
            });
        }
        cfg.validate(Some(n))?;
        let lim = model.joint_limits();
        let mut s = Supervisor {
            n,
            max_age_ns: cfg.max_age_ns().max(1),
            check_wrench: cfg.watchdog.check_wrench,
            auto_arm: cfg.auto_arm,
            reaction: cfg.watchdog.reaction,
            shutdown: cfg.shutdown,
            kp: [0.0; MAX_JOINTS],
            kd: [0.0; MAX_JOINTS],
            tau_max: [0.0; MAX_JOINTS],
            rate_step: [0.0; MAX_JOINTS],
            check_limits: cfg.limits.check_joint_limits,
            q_lo: [f64::NEG_INFINITY; MAX_JOINTS],
            q_hi: [f64::INFINITY; MAX_JOINTS],
            hold_lo: [f64::NEG_INFINITY; MAX_JOINTS],
            hold_hi: [f64::INFINITY; MAX_JOINTS],
            v_max: [f64::INFINITY; MAX_JOINTS],
            contact_enabled: cfg.contact.enabled,
            contact_thr: cfg.contact.threshold_n,
            loss_ns: (cfg.contact.loss_time_s * 1e9) as i64,
            regain_ns: (cfg.contact.regain_time_s * 1e9) as i64,
            resume: cfg.contact.resume,
            law_failures_to_fault: cfg.limits.law_failures_to_fault.max(1),
            model: model.clone(),
            data: Data::new(model),
            state: State::Inactive,
            counters: Counters::default(),
            q: [0.0; MAX_JOINTS],
            v: [0.0; MAX_JOINTS],
            have_q: false,
            joint_arrival: NONE,
            lambda: 0.0,
            wrench_arrival: NONE,
            joint_age: i64::MAX,
            wrench_age: i64::MAX,
            q_hold: [0.0; MAX_JOINTS],
            freeze: [0.0; MAX_JOINTS],
            prev: [0.0; MAX_JOINTS],
            have_prev: false,
            established: false,
            above_since: NONE,
            below_since: NONE,
            law_failures: 0,
            rearm_pending: false,
            last_refusal: None,
            decision: Decision { run_law: false, restart_law: false, state: State::Inactive },
            cmd: Command { tau: [0.0; MAX_JOINTS], n, publish: false, source: Source::None },
        };
        let m = cfg.limits.position_margin;
        // diagonal of the nominal mass matrix at the middle of the ranges (for the gains)
        let mut q_mid = vec![0.0; n];
        for (i, l) in lim.iter().enumerate().take(n) {
            if l.lower.is_finite() && l.upper.is_finite() {
                q_mid[i] = 0.5 * (l.lower + l.upper);
            }
        }
        let mut scratch = Data::new(model);
        let mdiag: Vec<f64> = {
            let mm = arm::crba(model, &mut scratch, &q_mid);
            (0..n).map(|i| if i < mm.nrows() && mm[(i, i)].is_finite() && mm[(i, i)] > 0.0 { mm[(i, i)] } else { 1.0 }).collect()
        };
        let w = cfg.hold.bandwidth_rad_s;
        for i in 0..n {
            let l = lim.get(i).copied().unwrap_or(arm::JointLimits {
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                velocity: 0.0,
                effort: 0.0,
            });
            let effort = if l.effort.is_finite() && l.effort > 0.0 { l.effort } else { 1000.0 };
            s.tau_max[i] = cfg.limits.tau_max.get(i).copied().unwrap_or(effort);
            s.rate_step[i] = cfg.limits.tau_rate_max.get(i).copied().unwrap_or(1e4) * cfg.period_s;
            s.kp[i] = cfg.hold.kp.get(i).copied().unwrap_or((w * w * mdiag[i]).min(2.0 * effort));
            s.kd[i] = cfg.hold.kd.get(i).copied().unwrap_or(2.0 * (s.kp[i] * mdiag[i]).sqrt());
            if l.lower.is_finite() && l.upper.is_finite() && l.upper > l.lower {
                s.q_lo[i] = l.lower + m;
                s.q_hi[i] = l.upper - m;
                // hold targets a further margin inside the trip points
                let mid = 0.5 * (l.lower + l.upper);
                s.hold_lo[i] = (l.lower + 2.0 * m).min(mid);
                s.hold_hi[i] = (l.upper - 2.0 * m).max(mid);
            }
            if l.velocity.is_finite() && l.velocity > 0.0 {
                s.v_max[i] = cfg.limits.velocity_factor * l.velocity;
            }
        }
        Ok(s)
    }

    pub fn n(&self) -> usize {
        self.n
    }
    pub fn state(&self) -> State {
        self.state
    }
    pub fn counters(&self) -> &Counters {
        &self.counters
    }
    /// Mutable access, for callers that count their own rejections in the same array.
    pub fn counters_mut(&mut self) -> &mut Counters {
        &mut self.counters
    }
    pub fn last_refusal(&self) -> Option<RearmRefusal> {
        self.last_refusal
    }
    pub fn contact_established(&self) -> bool {
        self.established
    }
    /// Joint position the Hold reaction holds (valid in Armed, ContactLost, Faulted).
    pub fn q_hold(&self) -> &[f64] {
        &self.q_hold[..self.n]
    }
    /// Effective torque limit per joint (N·m).
    pub fn tau_max(&self) -> &[f64] {
        &self.tau_max[..self.n]
    }
    /// Effective torque step limit per period, tau_rate_max·T (N·m).
    pub fn rate_step(&self) -> &[f64] {
        &self.rate_step[..self.n]
    }
    /// Effective Hold gains (Kp N·m/rad, Kd N·m·s/rad) per joint.
    pub fn hold_gains(&self) -> (&[f64], &[f64]) {
        (&self.kp[..self.n], &self.kd[..self.n])
    }
    pub fn last_command(&self) -> &Command {
        &self.cmd
    }
    pub fn status(&self) -> Status {
        Status {
            state: self.state,
            counters: self.counters,
            contact_established: self.established,
            last_refusal: self.last_refusal,
            q_hold: self.q_hold,
            n: self.n,
            joint_age_ns: self.joint_age,
            wrench_age_ns: self.wrench_age,
        }
    }

    /// Asks to (re-)arm; decided at the next [`Supervisor::begin`] (accepted →
    /// `Running` and `rearm_accepted`, else `rearm_refused` and [`Self::last_refusal`]).
    pub fn request_rearm(&mut self) {
        self.rearm_pending = true;
    }

    /// Seeds the torque-rate limiter with the torque the drive applies now (e.g. the
    /// measured effort) so the first command is rate-limited too. Ignored unless
    /// `tau` has `n` finite values.
    pub fn set_previous_torque(&mut self, tau: &[f64]) {
        if tau.len() == self.n && tau.iter().all(|x| x.is_finite()) {
            self.prev[..self.n].copy_from_slice(tau);
            self.have_prev = true;
        }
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
        for i in 0..self.n {
            if !(self.q[i] >= self.q_lo[i] && self.q[i] <= self.q_hi[i]) {
                return Some(Fault::PositionLimit { joint: i as u8 });
            }
        }
        for i in 0..self.n {
            if !(self.v[i].abs() <= self.v_max[i]) {
                return Some(Fault::VelocityLimit { joint: i as u8 });
            }
        }
        None
    }

    fn capture_hold(&mut self, clamp_to_limits: bool) {
        for i in 0..self.n {
            let mut x = self.q[i];
            if clamp_to_limits {
                x = x.max(self.hold_lo[i]).min(self.hold_hi[i]);
            }
            self.q_hold[i] = x;
        }
    }

    fn fault(&mut self, f: Fault) {
        if matches!(self.state, State::Faulted(_) | State::Stopped) {
            return;
        }
        self.counters.bump(match f {
            Fault::JointStatesStale => Counter::WatchdogJointStates,
            Fault::WrenchStale => Counter::WatchdogWrench,
            Fault::PositionLimit { .. } => Counter::PositionLimit,
            Fault::VelocityLimit { .. } => Counter::VelocityLimit,
            Fault::LawFailure => Counter::LawFault,
        });
        // ContactLost/Armed already hold a reference; keep it unless a limit needs a new one
        let keep = matches!(self.state, State::ContactLost | State::Armed);
        match f {
            Fault::PositionLimit { .. } => self.capture_hold(true),
            _ if keep => {}
            _ => self.capture_hold(false),
        }
        self.freeze = if self.have_prev { self.prev } else { [0.0; MAX_JOINTS] };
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
        if !(j_fresh && w_fresh) && !matches!(self.state, State::Inactive | State::Stopped) {
            self.counters.bump(Counter::StalePeriods);
        }

        match self.state {
            State::Stopped | State::Faulted(_) => {}
            State::Inactive => {
                if j_fresh && w_fresh {
                    if self.auto_arm {
                        self.enter_running(false);
                    } else {
                        self.capture_hold(true);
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
                            self.capture_hold(false);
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

    /// τ = g(q_hold) + Kp (q_hold − q) − Kd q'. Without fresh joint data the PD terms
    /// would be a constant push computed from an old sample, so only g(q_hold) is sent.
    fn hold_torque(&mut self, out: &mut [f64; MAX_JOINTS]) {
        let n = self.n;
        let feedback = self.fresh(self.joint_age);
        let g = arm::compute_gravity(&self.model, &mut self.data, &self.q_hold[..n]);
        for i in 0..n {
            let gi = g.get(i).copied().unwrap_or(0.0);
            out[i] = if feedback { gi + self.kp[i] * (self.q_hold[i] - self.q[i]) - self.kd[i] * self.v[i] } else { gi };
        }
    }

    /// Takes the law's torque (`None` when the law was not stepped or refused) and
    /// returns the limited command to send.
    pub fn finish(&mut self, law: Option<&[f64]>) -> &Command {
        let n = self.n;
        let mut cand = [0.0; MAX_JOINTS];
        let source = match self.state {
            State::Inactive => {
                self.cmd = Command { tau: [0.0; MAX_JOINTS], n, publish: false, source: Source::None };
                return &self.cmd;
            }
            State::Stopped => return &self.cmd,
            State::Running => {
                let usable = match law {
                    Some(t) if self.decision.run_law && t.len() == n && t.iter().all(|x| x.is_finite()) => {
                        cand[..n].copy_from_slice(t);
                        true
                    }
                    _ => false,
                };
                if usable {
                    self.law_failures = 0;
                    Source::Law
                } else {
                    self.counters.bump(Counter::LawRejected);
                    self.law_failures = self.law_failures.saturating_add(1);
                    if self.law_failures >= self.law_failures_to_fault {
                        self.fault(Fault::LawFailure);
                        self.hold_torque(&mut cand);
                        Source::Hold
                    } else if self.have_prev {
                        cand = self.prev;
                        Source::Freeze
                    } else {
                        self.capture_hold(false);
                        self.hold_torque(&mut cand);
                        Source::Hold
                    }
                }
            }
            State::Armed | State::ContactLost => {
                self.hold_torque(&mut cand);
                Source::Hold
            }
            State::Faulted(f) => {
                let r = match f {
                    Fault::JointStatesStale | Fault::WrenchStale => self.reaction,
                    _ => Reaction::Hold,
                };
                match r {
                    Reaction::Hold => {
                        self.hold_torque(&mut cand);
                        Source::Hold
                    }
                    Reaction::FreezeLastTorque => {
                        cand = self.freeze;
                        Source::Freeze
                    }
                    Reaction::ZeroTorque => Source::Zero,
                }
            }
        };
        self.limit(&mut cand);
        self.prev = cand;
        self.have_prev = true;
        self.cmd = Command { tau: cand, n, publish: true, source };
        &self.cmd
    }

    /// Non-finite → previous value (or 0); |τ| ≤ τ_max; |τ − τ_prev| ≤ rate·T.
    fn limit(&mut self, cand: &mut [f64; MAX_JOINTS]) {
        let (mut nf, mut clamped, mut rated) = (false, false, false);
        for i in 0..self.n {
            let tm = self.tau_max[i];
            let mut x = cand[i];
            if !x.is_finite() {
                nf = true;
                x = if self.have_prev { self.prev[i] } else { 0.0 };
            }
            if x > tm {
                x = tm;
                clamped = true;
            } else if x < -tm {
                x = -tm;
                clamped = true;
            }
            if self.have_prev {
                let (lo, hi) = (self.prev[i] - self.rate_step[i], self.prev[i] + self.rate_step[i]);
                if x > hi {
                    x = hi;
                    rated = true;
                } else if x < lo {
                    x = lo;
                    rated = true;
                }
                // prev is within ±tm, so lo/hi stay finite; re-apply the box for safety
                x = x.max(-tm).min(tm);
            }
            cand[i] = if x.is_finite() { x } else { 0.0 };
        }
        for i in self.n..MAX_JOINTS {
            cand[i] = 0.0;
        }
        if nf {
            self.counters.bump(Counter::NonFiniteCandidate);
        }
        if clamped {
            self.counters.bump(Counter::TorqueClamped);
        }
        if rated {
            self.counters.bump(Counter::TorqueRateClamped);
        }
    }

    /// [`begin`](Self::begin), the law, [`finish`](Self::finish) in one call. `law`
    /// gets `(restart, tau_out)` and returns whether `tau_out` is valid.
    pub fn step<F: FnOnce(bool, &mut [f64]) -> bool>(&mut self, input: &Input, law: F) -> &Command {
        let d = self.begin(input);
        if d.run_law {
            let mut buf = [0.0; MAX_JOINTS];
            let ok = law(d.restart_law, &mut buf[..self.n]);
            self.finish(if ok { Some(&buf[..self.n]) } else { None })
        } else {
            self.finish(None)
        }
    }

    /// The final safe command for SIGINT/SIGTERM (`shutdown` in the config): computed
    /// once, clamped to the torque limits (not rate-limited: it is the last command
    /// and stays applied), then the supervisor is `Stopped`. `publish` is false when
    /// nothing was ever sent (the arm was never commanded by this node).
    pub fn shutdown(&mut self) -> &Command {
        let n = self.n;
        self.counters.bump(Counter::Shutdown);
        let mut cand = [0.0; MAX_JOINTS];
        let source = match self.shutdown {
            ShutdownCommand::Gravity if self.have_q => {
                let g = arm::compute_gravity(&self.model, &mut self.data, &self.q[..n]);
                for i in 0..n {
                    cand[i] = g.get(i).copied().unwrap_or(0.0);
                }
                Source::Shutdown
            }
            ShutdownCommand::FreezeLastTorque if self.have_prev => {
                cand = self.prev;
                Source::Shutdown
            }
            _ => Source::Zero,
        };
        for i in 0..n {
            let tm = self.tau_max[i];
            let x = cand[i];
            cand[i] = if x.is_finite() { x.max(-tm).min(tm) } else { 0.0 };
        }
        let publish = self.have_prev;
        self.state = State::Stopped;
        self.decision = Decision { run_law: false, restart_law: false, state: State::Stopped };
        self.cmd = Command { tau: cand, n, publish, source };
        &self.cmd
    }
}
