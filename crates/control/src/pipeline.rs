//! The deployed control tick: one [`Pipeline::update`] per period, measurement in,
//! torque out. The ROS node, `hybrid-smc simulate` and the demo all run this code; the
//! node only moves bytes around it (read stage → update → write stage, as
//! ros2_controllers' `read()` / `update(time, period)` / `write()`).
//!
//! One period, in order:
//! 1. live gains / ramp-rate limits handed over since the last period are applied
//!    (between two steps; `hybrid::Controller::set_gains` keeps the integrators);
//! 2. a re-arm request goes to the supervisor;
//! 3. kinematics once at the newest q (forward kinematics; plus the tool Jacobian in
//!    known-J mode), on the one [`arm::Data`] of this pipeline; from it λ, the normal
//!    force: the measured force f (sensor frame) rotated to world axes with
//!    `world_R_sensor = world_R_tool(q) · tool_R_sensor` (`wrench.frame: sensor`; as is
//!    with `world`), then λ = n · f_world with n the plane normal pointing from the
//!    surface toward the arm: λ > 0 while the tool presses (ALGORITHM.md §3, eq. 14–15);
//! 4. the supervisor's `begin` (watchdog, joint limits, contact loss, re-arm) decides
//!    whether the law runs; entering `running` (re)starts it bumplessly; the very first
//!    start sets the initial target (`setpoint.initial_tool`, or hold the start joint
//!    configuration) and the pitch position setpoints keep (`setpoint.keep_pitch`);
//! 5. a new setpoint (merged from [`SetpointRequest`]s) is adopted with its ramp
//!    stretched to the rate limits from where the reference really starts (the ramp
//!    backstop: `limits.force_rate_max`, `limits.speed_max`);
//! 6. the law steps once per new joint sample (a timer faster than the sensor publishes
//!    nothing new: the drive's zero-order hold keeps the last command);
//! 7. the supervisor's `finish` limits the torque (or substitutes its reaction);
//! 8. after the write stage, [`Pipeline::published`] says whether the torque went out
//!    (a run of failures latches `command_publish_failed`).
//!
//! Allocation-free, panic-free on any input, no logging, no formatting: what happened
//! is in the returned [`Output`] and the [`EventLog`].
use arm::MAX_DOF;
use hybrid::{Measurement, Setpoint, Target};
use nalgebra::Vector3;
use safety::{Command, Counter, Decision, Joints, SetpointLimits, State, Supervisor, Wrench};

use crate::config::Config;
use crate::events::{Event, EventLog};
use crate::input::{JointSample, SetpointRequest, WrenchSample};
use crate::live::LiveControl;
use crate::model::Model;
use crate::params::WrenchFrame;
use crate::rearm::RearmOutcome;

/// What one period reads besides the pipeline's own state.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// The tick's monotonic clock (ns): the same clock as the samples' arrival times.
    pub now_ns: i64,
    /// How many joint samples were accepted so far (0 = none yet); a new value = a new
    /// sample in `joints`.
    pub joint_seq: u64,
    pub joints: &'a JointSample,
    /// The newest wrench (`arrival_ns` 0 = none yet).
    pub wrench: &'a WrenchSample,
    /// A re-arm (activate) request arrived since the last period.
    pub rearm: bool,
    /// New live gains / limits since the last period.
    pub live: Option<LiveControl>,
}

/// What one period produced.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    /// Send `command` (false: nothing new, e.g. no new sample since the last step).
    pub publish: bool,
    /// The law stepped on a new sample.
    pub stepped: bool,
    /// The supervisor's decision at the start of the period.
    pub decision: Decision,
    /// The limited torque (n = the arm's joints).
    pub command: Command,
}

/// The tick: model, workspace, law, supervisor and the reference.
pub struct Pipeline {
    model: Model,
    data: arm::Data,
    law: hybrid::Controller,
    sup: Supervisor,
    tau: [f64; MAX_DOF],
    have_tau: bool,
    last_step_seq: u64,
    started_once: bool,
    sp: Setpoint,
    sp_changed: bool,
    target_from_start: bool,
    fresh_target: bool,
    pitch: f64,
    sp_rate: SetpointLimits,
    lambda: f64,
    tool: [f64; 3],
    tool_x_axis: Vector3<f64>,
    last_state: State,
    events: EventLog,
}

impl Pipeline {
    /// Builds the tick for `model` from `cfg` (the same configuration the model was
    /// built from). Allocates (once).
    pub fn new(model: Model, cfg: &Config) -> Result<Pipeline, String> {
        let law = hybrid::Controller::new(cfg.law.clone(), Some(&model.arm), model.plane).map_err(|e| format!("controller configuration: {e}"))?;
        let sup = Supervisor::new(&cfg.safety, &model.arm).map_err(|e| format!("safety configuration: {e}"))?;
        let data = arm::Data::new(&model.arm);
        Ok(Pipeline {
            sp: Setpoint::joint(model.sp_force, &[], model.sp_ramp),
            pitch: model.sp_pitch,
            sp_rate: cfg.setpoint_limits(),
            model,
            data,
            law,
            sup,
            tau: [0.0; MAX_DOF],
            have_tau: false,
            last_step_seq: 0,
            started_once: false,
            sp_changed: false,
            target_from_start: true,
            fresh_target: false,
            lambda: 0.0,
            tool: [f64::NAN; 3],
            tool_x_axis: Vector3::x(),
            last_state: State::Inactive,
            events: EventLog::default(),
        })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }
    pub fn law(&self) -> &hybrid::Controller {
        &self.law
    }
    pub fn supervisor(&self) -> &Supervisor {
        &self.sup
    }
    /// The setpoint in use (after merging and the ramp backstop).
    pub fn setpoint(&self) -> &Setpoint {
        &self.sp
    }
    /// λ of the newest sample (N, > 0 pressing).
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
    /// Tool position (world, m) at the newest q (NaN before the first sample).
    pub fn tool(&self) -> [f64; 3] {
        self.tool
    }
    /// The pitch position setpoints get (rad).
    pub fn pitch(&self) -> f64 {
        self.pitch
    }
    /// The events of the periods since the last drain.
    pub fn events(&mut self) -> &mut EventLog {
        &mut self.events
    }

    /// A setpoint change, merged now into the current setpoint and adopted at the next
    /// period in which the law runs.
    pub fn submit(&mut self, r: SetpointRequest) {
        self.sp = r.merged(&self.sp, self.pitch);
        if r.sets_target() {
            self.target_from_start = false;
        }
        self.sp_changed = true;
    }

    /// One control period (module docs).
    pub fn update(&mut self, input: &Input) -> Output {
        let n = self.model.n;
        if let Some(lc) = input.live {
            self.sp_rate = lc.sp_rate;
            match self.law.set_gains(&lc.gains) {
                Ok(true) => self.events.push(Event::LiveApplied),
                Ok(false) => {}
                Err(e) => self.events.push(Event::LiveRefused(e)),
            }
        }
        let was_running = input.rearm && self.sup.state() == State::Running;
        if input.rearm {
            self.sup.request_rearm();
        }
        let (seq, js, w) = (input.joint_seq, input.joints, input.wrench);
        if seq != 0 {
            self.law.kinematics(&self.model.arm, &mut self.data, &js.q[..n]);
            let fs = Vector3::new(w.force[0], w.force[1], w.force[2]);
            let fw = match self.model.wrench_frame {
                WrenchFrame::Sensor => self.data.tool_rotation * self.model.tool_r_sensor * fs,
                WrenchFrame::World => fs,
            };
            self.lambda = self.model.plane.normal.dot(&fw);
            let t = &self.data.tool_position;
            self.tool = [t.x, t.y, t.z];
            self.tool_x_axis = self.data.tool_rotation.column(0).into_owned();
        }
        let sin = safety::Input {
            now_ns: input.now_ns,
            joints: (seq != 0).then(|| Joints { q: &js.q[..n], v: &js.v[..n], arrival_ns: js.arrival_ns }),
            wrench: (w.arrival_ns != 0 && seq != 0).then_some(Wrench { lambda: self.lambda, arrival_ns: w.arrival_ns }),
        };
        let d = self.sup.begin(&sin);
        self.note_state();
        if input.rearm {
            let running = d.state == State::Running;
            let refusal = if running { None } else { self.sup.last_refusal() };
            self.events.push(Event::Rearm(RearmOutcome { accepted: running, already_running: running && was_running, state: d.state, refusal }));
        }
        let mut stepped = false;
        let mut law_ok = false;
        if d.run_law {
            let m = Measurement { t: js.stamp, q: &js.q[..n], v: &js.v[..n], lambda: self.lambda, effort: js.has_effort.then_some(&js.effort[..n]) };
            let mut ready = true;
            if d.restart_law || !self.law.is_started() {
                match self.law.start(Some((&self.model.arm, &mut self.data)), &m) {
                    Ok(()) => {
                        if !self.started_once {
                            self.first_start(js);
                            if js.has_effort {
                                self.sup.set_previous_torque(&js.effort[..n]);
                            }
                        }
                        self.fresh_target = true;
                        self.last_step_seq = 0;
                    }
                    Err(e) => {
                        self.events.push(Event::LawRefused(e));
                        ready = false;
                    }
                }
            }
            if ready {
                if self.sp_changed || self.fresh_target {
                    let from_lambda = if self.fresh_target { self.lambda.max(0.0) } else { self.law.diagnostics().lambda_d };
                    self.sp_changed = false;
                    self.fresh_target = false;
                    self.limit_ramp(from_lambda);
                }
                if seq != self.last_step_seq {
                    match self.law.step(Some((&self.model.arm, &mut self.data)), &m, &self.sp, &mut self.tau[..n]) {
                        Ok(()) => {
                            self.have_tau = true;
                            law_ok = true;
                            stepped = true;
                            self.last_step_seq = seq;
                        }
                        Err(e) => self.events.push(Event::LawRefused(e)),
                    }
                } else if self.have_tau {
                    // no new sample since the last step (timer faster than the sensor):
                    // nothing new to send, the drive's ZOH keeps the last command
                    return Output { publish: false, stepped: false, decision: d, command: *self.sup.last_command() };
                }
            }
        }
        let law = if law_ok { Some(&self.tau[..n]) } else { None };
        let command = *self.sup.finish(&self.model.arm, &mut self.data, law);
        self.note_state();
        Output { publish: command.publish, stepped, decision: d, command }
    }

    /// The write stage's result for the command of this period: `ok` = the writer took
    /// it. A failure is an [`Event::PublishFailed`] and counted; failures in every period
    /// for `watchdog.publish_fail_time` (at least two) latch the fault
    /// `command_publish_failed` (the supervisor holds from the next period on).
    pub fn published(&mut self, ok: bool, now_ns: i64) {
        if !ok {
            self.events.push(Event::PublishFailed);
        }
        self.sup.publish_result(ok, now_ns);
        self.note_state();
    }

    /// The final command for SIGINT/SIGTERM (`safety.shutdown`); the supervisor is
    /// `stopped` after it.
    pub fn shutdown(&mut self) -> Command {
        let c = *self.sup.shutdown(&self.model.arm, &mut self.data);
        self.note_state();
        c
    }

    /// Lifecycle deactivate (active → inactive, `crate::lifecycle`): the same final
    /// command as [`Pipeline::shutdown`] (`safety.shutdown`, sent once), then nothing
    /// until [`Pipeline::activate`].
    pub fn deactivate(&mut self) -> Command {
        self.shutdown()
    }

    /// Lifecycle activate (inactive → active): the supervisor starts over from
    /// `inactive` (fresh data, then `auto_arm` or a re-arm), and the law restarts from
    /// the measurement when it runs again; the setpoint in force is kept.
    pub fn activate(&mut self) {
        self.sup.restart();
        self.note_state();
    }

    /// Lifecycle cleanup (inactive → unconfigured): forgets the run-time state — the
    /// setpoints received (back to the configured ones), the first start (the next
    /// start takes its target from the arm again) — as after [`Pipeline::new`].
    pub fn cleanup(&mut self) {
        self.sp = Setpoint::joint(self.model.sp_force, &[], self.model.sp_ramp);
        self.pitch = self.model.sp_pitch;
        self.started_once = false;
        self.sp_changed = false;
        self.target_from_start = true;
        self.fresh_target = false;
        self.have_tau = false;
        self.last_step_seq = 0;
    }

    fn note_state(&mut self) {
        let st = self.sup.state();
        if st != self.last_state {
            self.events.push(Event::State { from: self.last_state, to: st });
            self.last_state = st;
        }
    }

    /// Stretches the adopted setpoint's ramp time when its quintic would exceed
    /// `limits.force_rate_max` / `limits.speed_max` from where the reference starts:
    /// `from_lambda` (the current λd reference, or the measured λ after a law (re)start)
    /// and the measured tool position. A margin of 1 % + one period keeps a receiver's
    /// own stretch (from a slightly older snapshot) from being re-stretched. Counted
    /// `setpoint_ramp_stretched`.
    fn limit_ramp(&mut self, from_lambda: f64) {
        let t = self.tool;
        let d_pos = match self.sp.target {
            Target::Tool { x, y, .. } => ((x - t[0]).powi(2) + (y - t[1]).powi(2)).sqrt(),
            _ => 0.0,
        };
        let (need, _) = self.sp_rate.min_ramp_time(self.sp.lambda_d - from_lambda, d_pos);
        if need.is_finite() && need > self.sp.ramp_time * 1.01 + self.model.period_s {
            self.events.push(Event::RampStretched { requested_s: self.sp.ramp_time, stretched_s: need });
            self.sp.ramp_time = need;
            self.sup.counters_mut().bump(Counter::SetpointRampStretched);
        }
    }

    /// The very first start: the initial target (hold the start joint configuration, or
    /// `setpoint.initial_tool`) unless a target was requested already, and the pitch kept
    /// by position setpoints (ϑ = asin(−n·a), a the tool x axis).
    fn first_start(&mut self, js: &JointSample) {
        self.started_once = true;
        if self.target_from_start {
            self.sp.target = match self.model.initial_tool {
                Some(t) => Target::Tool { x: t[0], y: t[1], pitch: t[2] },
                None => Target::Joint { q1d: self.model.q1_of(&js.q) },
            };
        }
        if self.model.keep_pitch {
            self.pitch = (-self.model.plane.normal.dot(&self.tool_x_axis)).clamp(-1.0, 1.0).asin();
            self.events.push(Event::StartPitch(self.pitch));
        }
    }
}
