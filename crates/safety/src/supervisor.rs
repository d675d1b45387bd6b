//! The per-period safety supervisor: the [`StateMachine`], the [`HoldLaw`] and the
//! [`Limiter`] composed, plus the stale-data reactions and the final command on
//! shutdown.
//!
//! Call order each control period: [`Supervisor::begin`] with the newest validated
//! samples → if [`Decision::run_law`], step the control law → [`Supervisor::finish`] with
//! its torque → publish [`Command::tau`] if [`Command::publish`]. [`Supervisor::step`] does
//! the three with a closure. The supervisor holds no arm model: the hold law's gravity
//! is evaluated on the caller's one `arm::Model` / `arm::Data` (Pinocchio style), passed
//! to `finish` and `shutdown`. Everything here is allocation-free and never panics
//! (inputs of the wrong length or with NaN/Inf are refused and counted).
use arm::{Data, Model, MAX_DOF};

use crate::config::{ConfigError, Reaction, SafetyConfig, ShutdownCommand};
use crate::counters::Counters;
use crate::hold::HoldLaw;
use crate::limiter::Limiter;
use crate::state::StateMachine;
use crate::types::{Command, Decision, Fault, Input, RearmRefusal, Source, State, Status};

/// The safety supervisor (one per controller, owned by the control thread).
pub struct Supervisor {
    n: usize,
    sm: StateMachine,
    hold: HoldLaw,
    limiter: Limiter,
    reaction: Reaction,
    shutdown: ShutdownCommand,
    freeze: [f64; MAX_DOF],
    cmd: Command,
}

impl Supervisor {
    /// Builds the supervisor for the nominal `model`; checks `cfg` against it. Allocates
    /// (the hold gains' mass matrix): call once.
    pub fn new(cfg: &SafetyConfig, model: &Model) -> Result<Supervisor, ConfigError> {
        let n = model.nv();
        if n == 0 || n > MAX_DOF {
            return Err(ConfigError { key: "urdf".into(), value: format!("{n} joints"), allowed: format!("1..={MAX_DOF} actuated joints") });
        }
        cfg.validate(n)?;
        let mut tau_max = [0.0; MAX_DOF];
        let mut rate_step = [0.0; MAX_DOF];
        for i in 0..n {
            tau_max[i] = cfg.limits.tau_max.get(i).copied().unwrap_or(arm::hold::effort_limit(model, i));
            rate_step[i] = cfg.limits.tau_rate_max.get(i).copied().unwrap_or(1e4) * cfg.period_s;
        }
        Ok(Supervisor {
            n,
            sm: StateMachine::new(cfg, model),
            hold: HoldLaw::new(model, &cfg.hold, cfg.limits.position_margin),
            limiter: Limiter::new(&tau_max[..n], &rate_step[..n]),
            reaction: cfg.watchdog.reaction,
            shutdown: cfg.shutdown,
            freeze: [0.0; MAX_DOF],
            cmd: Command { tau: [0.0; MAX_DOF], n, publish: false, source: Source::None },
        })
    }

    pub fn n(&self) -> usize {
        self.n
    }
    pub fn state(&self) -> State {
        self.sm.state()
    }
    pub fn counters(&self) -> &Counters {
        self.sm.counters()
    }
    /// Mutable access, for callers that count their own events in the same array.
    pub fn counters_mut(&mut self) -> &mut Counters {
        &mut self.sm.counters
    }
    pub fn last_refusal(&self) -> Option<RearmRefusal> {
        self.sm.last_refusal()
    }
    pub fn contact_established(&self) -> bool {
        self.sm.contact_established()
    }
    /// Joint position the Hold reaction holds (valid in Armed, ContactLost, Faulted).
    pub fn q_hold(&self) -> &[f64] {
        self.hold.q_hold()
    }
    /// Effective torque limit per joint (N·m).
    pub fn tau_max(&self) -> &[f64] {
        self.limiter.tau_max()
    }
    /// Effective torque step limit per period, tau_rate_max·T (N·m).
    pub fn rate_step(&self) -> &[f64] {
        self.limiter.rate_step()
    }
    /// Effective Hold gains (Kp N·m/rad, Kd N·m·s/rad) per joint.
    pub fn hold_gains(&self) -> (&[f64], &[f64]) {
        let g = self.hold.gains();
        (g.kp(), g.kd())
    }
    pub fn last_command(&self) -> &Command {
        &self.cmd
    }
    pub fn status(&self) -> Status {
        let (joint_age_ns, wrench_age_ns) = self.sm.ages();
        Status {
            state: self.sm.state(),
            counters: *self.sm.counters(),
            contact_established: self.sm.contact_established(),
            last_refusal: self.sm.last_refusal(),
            q_hold: self.hold.q_hold_array(),
            n: self.n,
            joint_age_ns,
            wrench_age_ns,
        }
    }

    /// Asks to (re-)arm; decided at the next [`Supervisor::begin`] (accepted →
    /// `Running` and `rearm_accepted`, else `rearm_refused` and [`Self::last_refusal`]).
    pub fn request_rearm(&mut self) {
        self.sm.request_rearm();
    }

    /// Seeds the torque-rate limiter with the torque the drive applies now (e.g. the
    /// measured effort) so the first command is rate-limited too. Ignored unless
    /// `tau` has `n` finite values.
    pub fn set_previous_torque(&mut self, tau: &[f64]) {
        self.limiter.set_previous(tau);
    }

    /// What the state machine asked for after a transition: a hold target, and the
    /// torque to freeze when a fault was latched.
    fn apply_transition(&mut self) {
        if let Some(c) = self.sm.take_capture() {
            self.hold.capture(self.sm.q(), c.inside_limits);
        }
        if self.sm.take_faulted() {
            self.freeze = self.limiter.previous().copied().unwrap_or([0.0; MAX_DOF]);
        }
    }

    /// Takes the newest samples, advances the state machine, and says whether to step
    /// the law.
    pub fn begin(&mut self, input: &Input) -> Decision {
        let d = self.sm.begin(input);
        self.apply_transition();
        d
    }

    fn hold_torque(&self, model: &Model, data: &mut Data, out: &mut [f64; MAX_DOF]) {
        self.hold.torque(model, data, self.sm.q(), self.sm.v(), self.sm.joints_fresh(), out);
    }

    /// Takes the law's torque (`None` when the law was not stepped or refused) and
    /// returns the limited command to send. `model` / `data`: the nominal model for the
    /// hold law (its gravity overwrites the body poses in `data`).
    pub fn finish(&mut self, model: &Model, data: &mut Data, law: Option<&[f64]>) -> &Command {
        let n = self.n;
        let mut cand = [0.0; MAX_DOF];
        let source = match self.sm.state() {
            State::Inactive => {
                self.cmd = Command { tau: [0.0; MAX_DOF], n, publish: false, source: Source::None };
                return &self.cmd;
            }
            State::Stopped => return &self.cmd,
            State::Running => match law {
                Some(t) if self.sm.run_law() && t.len() == n && t.iter().all(|x| x.is_finite()) => {
                    cand[..n].copy_from_slice(t);
                    self.sm.law_ok();
                    Source::Law
                }
                _ => {
                    let faulted = self.sm.law_failed();
                    self.apply_transition();
                    match self.limiter.previous() {
                        Some(prev) if !faulted => {
                            cand = *prev;
                            Source::Freeze
                        }
                        _ => {
                            if !faulted {
                                self.hold.capture(self.sm.q(), false);
                            }
                            self.hold_torque(model, data, &mut cand);
                            Source::Hold
                        }
                    }
                }
            },
            State::Armed | State::ContactLost => {
                self.hold_torque(model, data, &mut cand);
                Source::Hold
            }
            State::Faulted(f) => {
                let r = match f {
                    Fault::JointStatesStale | Fault::WrenchStale => self.reaction,
                    _ => Reaction::Hold,
                };
                match r {
                    Reaction::Hold => {
                        self.hold_torque(model, data, &mut cand);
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
        self.limiter.limit(&mut cand, &mut self.sm.counters);
        self.cmd = Command { tau: cand, n, publish: true, source };
        &self.cmd
    }

    /// [`begin`](Self::begin), the law, [`finish`](Self::finish) in one call. `law`
    /// gets `(restart, tau_out)` and returns whether `tau_out` is valid.
    pub fn step<F: FnOnce(bool, &mut [f64]) -> bool>(&mut self, model: &Model, data: &mut Data, input: &Input, law: F) -> &Command {
        let d = self.begin(input);
        if d.run_law {
            let mut buf = [0.0; MAX_DOF];
            let ok = law(d.restart_law, &mut buf[..self.n]);
            self.finish(model, data, if ok { Some(&buf[..self.n]) } else { None })
        } else {
            self.finish(model, data, None)
        }
    }

    /// Tells the supervisor whether the command it returned this period went out
    /// (`ok`; the writer refused it or blocked past its time otherwise), at `now_ns`.
    /// See [`StateMachine::publish_result`]: a long enough run of failures latches
    /// [`Fault::CommandPublishFailed`] (reaction: hold, from the next period).
    /// Returns whether it faulted now.
    pub fn publish_result(&mut self, ok: bool, now_ns: i64) -> bool {
        let f = self.sm.publish_result(ok, now_ns);
        self.apply_transition();
        f
    }

    /// After [`Supervisor::shutdown`] (lifecycle deactivate), back to `Inactive`: the next
    /// fresh data arm it as at start (`auto_arm`), and the torque rate limit continues
    /// from the last command sent (the shutdown command, which the drive still holds).
    pub fn restart(&mut self) {
        self.sm.restart();
    }

    /// The final safe command for SIGINT/SIGTERM (`shutdown` in the config): computed
    /// once, clamped to the torque limits (not rate-limited: it is the last command
    /// and stays applied), then the supervisor is `Stopped`. `publish` is false when
    /// nothing was ever sent (the arm was never commanded by this node).
    pub fn shutdown(&mut self, model: &Model, data: &mut Data) -> &Command {
        let n = self.n;
        let mut cand = [0.0; MAX_DOF];
        let source = match (self.shutdown, self.limiter.previous()) {
            (ShutdownCommand::Gravity, _) if self.sm.have_q() => {
                let g = arm::compute_gravity(model, data, self.sm.q());
                for (c, gi) in cand.iter_mut().zip(g.iter()).take(n) {
                    *c = *gi;
                }
                Source::Shutdown
            }
            (ShutdownCommand::FreezeLastTorque, Some(prev)) => {
                cand = *prev;
                Source::Shutdown
            }
            _ => Source::Zero,
        };
        self.limiter.clamp_only(&mut cand);
        let publish = self.limiter.previous().is_some();
        self.sm.stop();
        self.cmd = Command { tau: cand, n, publish, source };
        &self.cmd
    }
}
