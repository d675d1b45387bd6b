//! The hybrid force/position controller step (paper §4 and §4.1).
//!
//! Sampling order (ALGORITHM.md §5): read q, q', λ at t_k; compute s1, s2; compute
//! v1 (position law on s1) and v2 (force law on s2); integrate τ1 += T·v1, τ2 += T·v2
//! (with limits and anti-windup); output τ and hold it for the period.
//!
//! * Known J (§4, eq. 16–18): τ = H⁺(q_k)·τ1 + Jᵀ(q_k)·τ2 ([`crate::decoupling`]); then
//!   M*·q1'' = θ1 + τ1 and λ = θ2 − Z H⁺ τ1 − τ2, hence λ' = ψ2 − Z H⁺ v1 − v2 and the
//!   stabilising force law is **v2 = +K2·sign(λ − λd)** (ALGORITHM.md §5; the "natural"
//!   −K2 is positive feedback).
//! * Uncertain J (§4.1, eq. 19–23): τ1, τ2 are the joint torques of q1 and q2; on s1 = 0,
//!   λ' = φ3 − J2⁻ᵀ·τ2' (eq. 23), so **v2 = +K2·sign(J2)·sign(λ − λd)**. No model is
//!   evaluated in the step.
//! * Position law: s1 = e1' + c·e1 with e1 = q1 − q1d(t); s1'' = M*⁻¹·v1 + (bounded)
//!   (B11 = M*⁻¹, positive definite, so the smc laws' "+d" convention holds without a sign
//!   flip). Algorithm 1 per component (direct, the default) or its observer variant; the
//!   baselines (first-order, super-twisting) output the torque offset directly:
//!   τ1 = τ1(start) + u(s1).
//!
//! **Model and data** (Pinocchio style): the controller holds no arm model of its own.
//! The caller owns one immutable [`arm::Model`] and one reusable [`arm::Data`] per thread
//! and passes them in (`arm: Option<(&Model, &mut Data)>`). Before [`Controller::start`]
//! and [`Controller::step`] it evaluates the kinematics once at the measured q with
//! [`Controller::kinematics`] (forward kinematics; plus the tool Jacobian in known-J
//! mode), which the step then reads instead of recomputing them.
use arm::{compute_gravity, compute_tool_jacobian, forward_kinematics, Data, Model, Plane, MAX_DOF};
use smc::{Channel, FirstOrderParams, LawConfig, MultiLaw, ObserverParams, SuboptimalParams, SuperTwistingParams};

use crate::config::{field_err, ConfigError, ControllerConfig, Law, Mode, Start};
use crate::decoupling::Decoupling;
use crate::gains::GainCheck;
use crate::live::{GainError, LiveGains};
use crate::plan::{Plan, PlanError, Reference};
use crate::setpoint::Setpoint;
use crate::types::{Diagnostics, Measurement, Phase, StepError};

// The law's channels are the q1 joints: smc must hold as many as the arm has joints.
const _: () = assert!(smc::MAX_CHANNELS >= MAX_DOF);

/// The controller. Construct with [`Controller::new`], then [`Controller::start`], then
/// [`Controller::step`] every period.
pub struct Controller {
    cfg: ControllerConfig,
    plane: Plane,
    n: usize,
    n1: usize,
    q2: usize,
    q1_idx: [usize; MAX_DOF],
    c: [f64; MAX_DOF],
    law: MultiLaw,
    integrated: bool,
    tau_max: [f64; MAX_DOF],
    rate_max: [f64; MAX_DOF],
    // state
    started: bool,
    x1: [f64; MAX_DOF],
    x2: f64,
    x1_start: [f64; MAX_DOF],
    tau_prev: [f64; MAX_DOF],
    t_prev: f64,
    plan: Plan,
    active_sp: Option<Setpoint>,
    rejected_sp: Option<Setpoint>,
    reference: Reference,
    diag: Diagnostics,
    report: GainCheck,
    dec: Decoupling,
}

/// The law's channel configuration for q1 component `i` with Algorithm 1 gains
/// (wm, α, β) — also used when gains change live.
fn channel_config(cfg: &ControllerConfig, i: usize, wm: f64, alpha: f64, beta: f64) -> LawConfig {
    let guard = cfg.noise_guard.get(i).copied().unwrap_or(0.0);
    let alg = SuboptimalParams::new(wm, alpha, beta).with_guard(guard);
    match (cfg.law, &cfg.observer, &cfg.super_twisting) {
        (Law::SecondOrderObserver, Some(o), _) => LawConfig::Observer(ObserverParams { alg, p: o.p[i], gamma: o.gamma[i], cz: o.cz[i] }),
        (Law::FirstOrder, _, _) => LawConfig::FirstOrder(FirstOrderParams { k: cfg.first_order_gain[i], phi: cfg.first_order_boundary_layer }),
        (Law::SuperTwisting, _, Some(s)) => LawConfig::SuperTwisting(SuperTwistingParams::new(s.k1[i], s.k2[i])),
        _ => LawConfig::SecondOrder(alg),
    }
}

impl Controller {
    /// Build from a configuration (checked with [`ControllerConfig::validate`]). `model`,
    /// when given, must have the configuration's joints in the same order; known-J mode
    /// needs one (it is passed again at every step, see the module docs).
    pub fn new(cfg: ControllerConfig, model: Option<&Model>, plane: Plane) -> Result<Controller, ConfigError> {
        cfg.validate()?;
        let n = cfg.n();
        let n1 = n - 1;
        let q2 = cfg.q2_index().ok_or_else(|| field_err("q2_joint", "not in joint_names", "one of joint_names"))?;
        match model {
            None if cfg.mode == Mode::KnownJ => return Err(field_err("mode", "known_j needs the arm model", "uncertain_j without a model")),
            Some(m) if m.joint_names() != cfg.joint_names.as_slice() => {
                return Err(ConfigError::Model(format!("model joints {:?} differ from joint_names {:?} (same names, same order required)", m.joint_names(), cfg.joint_names)))
            }
            _ => {}
        }
        let mut q1_idx = [0usize; MAX_DOF];
        for (k, j) in (0..n).filter(|&j| j != q2).enumerate() {
            q1_idx[k] = j;
        }
        let mut cfgs = [LawConfig::FirstOrder(FirstOrderParams { k: 1.0, phi: 0.0 }); MAX_DOF];
        for (i, c) in cfgs.iter_mut().enumerate().take(n1) {
            *c = channel_config(&cfg, i, cfg.wm[i], cfg.alpha[i], cfg.beta[i]);
        }
        let law = MultiLaw::new(&cfgs[..n1]).map_err(|e| field_err("law", e.to_string(), "see smc parameter ranges"))?;
        let mut c = [0.0; MAX_DOF];
        c[..n1].copy_from_slice(&cfg.c);
        let mut tau_max = [0.0; MAX_DOF];
        tau_max[..n].copy_from_slice(&cfg.tau_max);
        let mut rate_max = [0.0; MAX_DOF];
        rate_max[..n].copy_from_slice(&cfg.tau_rate_max);
        let report = crate::gains::report(&cfg);
        let mut diag = Diagnostics { n, n1, ..Default::default() };
        for i in 0..n1 {
            diag.gain_condition_holds[i] = report.channel_holds(i);
        }
        diag.gains_certified = report.all_hold();
        Ok(Controller {
            plan: Plan::hold(n1, &[0.0; MAX_DOF], 0.0),
            integrated: cfg.law.is_algorithm1(),
            dec: Decoupling::new(n, q2, &q1_idx[..n1]),
            cfg,
            plane,
            n,
            n1,
            q2,
            q1_idx,
            c,
            law,
            tau_max,
            rate_max,
            started: false,
            x1: [0.0; MAX_DOF],
            x2: 0.0,
            x1_start: [0.0; MAX_DOF],
            tau_prev: [0.0; MAX_DOF],
            t_prev: f64::NEG_INFINITY,
            active_sp: None,
            rejected_sp: None,
            reference: Reference::default(),
            diag,
            report,
        })
    }

    /// The configuration (with the live gains in use).
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The last diagnostics snapshot.
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diag
    }

    /// The gain-condition report computed at construction (eq. 4 / eq. 10).
    pub fn gain_report(&self) -> &smc::gains::GainReport {
        &self.report.inner
    }

    /// Whether [`Controller::start`] succeeded.
    pub fn is_started(&self) -> bool {
        self.started
    }

    /// Evaluates, once, the kinematics the step reads at `q`: forward kinematics (tool
    /// pose), and in known-J mode the tool Jacobian. Allocation-free.
    pub fn kinematics(&self, model: &Model, data: &mut Data, q: &[f64]) {
        match self.cfg.mode {
            Mode::KnownJ => compute_tool_jacobian(model, data, q),
            Mode::UncertainJ => forward_kinematics(model, data, q),
        }
    }

    fn check_measurement(&self, m: &Measurement) -> Result<(), StepError> {
        let n = self.n;
        for (what, v) in [("q", m.q), ("v", m.v)] {
            if v.len() != n {
                return Err(StepError::BadLength { what, got: v.len(), expected: n });
            }
        }
        if !m.t.is_finite() {
            return Err(StepError::NonFinite { what: "t" });
        }
        if !m.q.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFinite { what: "q" });
        }
        if !m.v.iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFinite { what: "v" });
        }
        if !m.lambda.is_finite() {
            return Err(StepError::NonFinite { what: "lambda" });
        }
        match m.effort {
            Some(e) if e.len() != n => Err(StepError::BadLength { what: "effort", got: e.len(), expected: n }),
            _ => Ok(()),
        }
    }

    /// Bumpless start: integrators from the gravity-holding torque g(q0) of the nominal
    /// model (so λ(0) ≈ 0 when resting on the plane) or from the measured effort; the
    /// reference holds q1(0) with λd = max(λ(0), 0) until the first setpoint arrives.
    /// Known-J mode reads the Jacobian of [`Controller::kinematics`] at `m.q`.
    /// Allocation-free.
    pub fn start(&mut self, arm: Option<(&Model, &mut Data)>, m: &Measurement) -> Result<(), StepError> {
        let r = self.start_inner(arm, m);
        if r.is_err() {
            self.diag.rejected += 1;
        }
        r
    }

    fn start_inner(&mut self, mut arm: Option<(&Model, &mut Data)>, m: &Measurement) -> Result<(), StepError> {
        self.check_measurement(m)?;
        let n = self.n;
        if self.cfg.mode == Mode::KnownJ {
            let Some((_, data)) = arm.as_mut() else { return Err(StepError::NeedsModel) };
            self.dec.update(&data.tool_jacobian, &self.plane.normal);
        }
        let mut tau0 = [0.0; MAX_DOF];
        match self.cfg.start {
            Start::GravityHold => {
                let Some((model, data)) = arm else { return Err(StepError::NeedsModel) };
                let g = compute_gravity(model, data, m.q);
                for i in 0..n {
                    tau0[i] = g[i];
                }
            }
            Start::MeasuredEffort => {
                let Some(e) = m.effort else { return Err(StepError::MissingEffort) };
                if !e.iter().all(|x| x.is_finite()) {
                    return Err(StepError::NonFinite { what: "effort" });
                }
                tau0[..n].copy_from_slice(e);
            }
        }
        for i in 0..n {
            tau0[i] = tau0[i].clamp(-self.tau_max[i], self.tau_max[i]);
        }
        if self.cfg.mode == Mode::KnownJ {
            let (mut x1, mut x2) = ([0.0; MAX_DOF], 0.0);
            self.dec.unmap(&tau0, &mut x1, &mut x2);
            self.x1 = x1;
            self.x2 = x2;
        } else {
            for k in 0..self.n1 {
                self.x1[k] = tau0[self.q1_idx[k]];
            }
            self.x2 = tau0[self.q2];
        }
        self.x1_start = self.x1;
        self.tau_prev = tau0;
        self.law.reset();
        let mut q1 = [0.0; MAX_DOF];
        for k in 0..self.n1 {
            q1[k] = m.q[self.q1_idx[k]];
        }
        // keep the preallocated table; reset to a hold at q1(0)
        self.plan.reset_hold(&q1, m.lambda.max(0.0), m.t);
        self.plan.eval(m.t, &mut self.reference);
        self.active_sp = None;
        self.rejected_sp = None;
        self.t_prev = m.t;
        self.started = true;
        self.diag.tau = tau0;
        self.diag.tau_dot = [0.0; MAX_DOF];
        self.diag.t = m.t;
        Ok(())
    }

    /// One control period. Writes n joint torques to `tau_out` (hold them until the next
    /// call). `arm`: the model and the data holding [`Controller::kinematics`] at `m.q`
    /// (needed in known-J mode and when a setpoint on the plane must be solved by IK).
    /// Allocation-free and panic-free; on error `tau_out` is untouched and the rejection
    /// is counted in [`Diagnostics::rejected`].
    pub fn step(&mut self, arm: Option<(&Model, &mut Data)>, m: &Measurement, sp: &Setpoint, tau_out: &mut [f64]) -> Result<(), StepError> {
        let r = self.step_inner(arm, m, sp, tau_out);
        if r.is_err() {
            self.diag.rejected += 1;
        }
        r
    }

    fn step_inner(&mut self, mut arm: Option<(&Model, &mut Data)>, m: &Measurement, sp: &Setpoint, tau_out: &mut [f64]) -> Result<(), StepError> {
        if !self.started {
            return Err(StepError::NotStarted);
        }
        self.check_measurement(m)?;
        if tau_out.len() != self.n {
            return Err(StepError::BadLength { what: "tau_out", got: tau_out.len(), expected: self.n });
        }
        if m.t < self.t_prev {
            return Err(StepError::BadTime);
        }
        let (n, n1, q2) = (self.n, self.n1, self.q2);
        let dt = self.cfg.period_s;
        // known J: A(q_k) from the Jacobian evaluated at q_k, read before a re-plan's IK
        // overwrites the data
        let j2 = match (self.cfg.mode, arm.as_mut()) {
            (Mode::KnownJ, Some((_, data))) => self.dec.update(&data.tool_jacobian, &self.plane.normal),
            (Mode::KnownJ, None) => return Err(StepError::NeedsModel),
            (Mode::UncertainJ, _) => self.cfg.sign_j2,
        };

        // setpoint change → plan (IK only here, with the model)
        if self.active_sp.as_ref() != Some(sp) {
            if self.rejected_sp.as_ref() == Some(sp) {
                return Err(StepError::Setpoint(PlanError::Invalid));
            }
            let mut now = Reference::default();
            self.plan.eval(m.t, &mut now);
            let model = arm.as_mut().map(|(a, b)| (&**a, &mut **b));
            if let Err(e) = self.plan.replan(sp, m.t, &now, m.q, &self.q1_idx[..n1], model, &self.plane) {
                self.rejected_sp = Some(*sp);
                return Err(StepError::Setpoint(e));
            }
            self.active_sp = Some(*sp);
        }
        self.plan.eval(m.t, &mut self.reference);
        let rf = &self.reference;

        // sliding variables
        let mut s1 = [0.0; MAX_DOF];
        let mut s1max = 0.0f64;
        for k in 0..n1 {
            let j = self.q1_idx[k];
            s1[k] = (m.v[j] - rf.q1d_dot[k]) + self.c[k] * (m.q[j] - rf.q1d[k]);
            s1max = s1max.max(s1[k].abs());
        }
        let s2 = m.lambda - rf.lambda_d;

        // laws
        let mut v1 = [0.0; MAX_DOF];
        let _rep = self.law.step(&s1[..n1], dt, &mut v1[..n1]);
        let v2 = match self.cfg.mode {
            Mode::KnownJ => self.cfg.k2 * smc::sign(s2),
            Mode::UncertainJ => self.cfg.k2 * self.cfg.sign_j2 * smc::sign(s2),
        };

        // feasible box per joint: torque limits ∩ rate limits around the previous output
        let mut lo = [0.0; MAX_DOF];
        let mut hi = [0.0; MAX_DOF];
        for i in 0..n {
            lo[i] = (-self.tau_max[i]).max(self.tau_prev[i] - self.rate_max[i] * dt);
            hi[i] = self.tau_max[i].min(self.tau_prev[i] + self.rate_max[i] * dt);
        }
        let mut x1 = self.x1;
        let mut x2 = self.x2 + dt * v2;
        for k in 0..n1 {
            x1[k] = if self.integrated { self.x1[k] + dt * v1[k] } else { self.x1_start[k] + v1[k] };
        }
        let mut tau = [0.0; MAX_DOF];
        let mut sat = [false; MAX_DOF];
        match self.cfg.mode {
            Mode::UncertainJ => {
                // clamped integration = stop integrating a saturated channel in the direction
                // of saturation (the state never winds beyond the limit)
                for k in 0..n1 {
                    let j = self.q1_idx[k];
                    let c = x1[k].clamp(lo[j], hi[j]);
                    sat[j] = c != x1[k];
                    x1[k] = c;
                    tau[j] = c;
                }
                let c = x2.clamp(lo[q2], hi[q2]);
                sat[q2] = c != x2;
                x2 = c;
                tau[q2] = c;
            }
            Mode::KnownJ => {
                self.dec.map(&x1, x2, &mut tau);
                let mut any = false;
                for i in 0..n {
                    let c = tau[i].clamp(lo[i], hi[i]);
                    if c != tau[i] {
                        sat[i] = true;
                        any = true;
                        tau[i] = c;
                    }
                }
                if any {
                    // back-calculation: the integrators take the values that produce the
                    // saturated torque (no windup in the transformed coordinates)
                    self.dec.unmap(&tau, &mut x1, &mut x2);
                }
            }
        }
        if !self.integrated {
            // the baselines keep their own state; only the force integrator persists
            x1 = self.x1;
        }
        if !tau[..n].iter().all(|x| x.is_finite()) {
            return Err(StepError::NonFinite { what: "computed torque" });
        }
        self.x1 = x1;
        self.x2 = x2;
        tau_out.copy_from_slice(&tau[..n]);

        let d = &mut self.diag;
        d.t = m.t;
        d.s1 = s1;
        for (k, c) in self.law.channels().iter().enumerate() {
            d.e_m[k] = c.extremum().unwrap_or(f64::NAN);
        }
        d.s2 = s2;
        d.lambda = m.lambda;
        d.lambda_d = self.reference.lambda_d;
        d.q1d = self.reference.q1d;
        d.q1d_dot = self.reference.q1d_dot;
        let inv_dt = if m.t > self.t_prev { 1.0 / (m.t - self.t_prev) } else { 1.0 / dt };
        for i in 0..n {
            d.tau_dot[i] = (tau[i] - self.tau_prev[i]) * inv_dt;
        }
        d.tau = tau;
        d.v1 = v1;
        d.v2 = v2;
        d.tau1 = self.x1;
        d.tau2 = self.x2;
        d.phase = if s1max < self.cfg.sliding_threshold { Phase::Sliding } else { Phase::Reaching };
        d.saturated = sat;
        d.j2 = j2;
        d.contact = m.lambda > self.cfg.contact_threshold_n;
        d.steps += 1;
        self.tau_prev = tau;
        self.t_prev = m.t;
        Ok(())
    }

    /// The gains in use.
    pub fn live_gains(&self) -> LiveGains {
        LiveGains::from_config(&self.cfg)
    }

    /// Applies new gains between two steps (see [`crate::live`]). `Ok(true)` when
    /// something changed, `Ok(false)` for the same gains, `Err` (nothing changed) for a
    /// gain that would break the law. WM/α/β apply to the Algorithm 1 laws only.
    /// Allocation-free and panic-free.
    pub fn set_gains(&mut self, g: &LiveGains) -> Result<bool, GainError> {
        let n1 = self.n1;
        if g.n1 != n1 || n1 > MAX_DOF {
            return Err(GainError { field: "n1", index: g.n1 });
        }
        let bad = |x: f64| !(x.is_finite() && x > 0.0);
        if let Some(i) = (0..n1).find(|&i| bad(g.c[i])) {
            return Err(GainError { field: "c", index: i });
        }
        if bad(g.k2) {
            return Err(GainError { field: "k2", index: 0 });
        }
        let cur = self.live_gains();
        if cur == *g {
            return Ok(false);
        }
        // build every changed channel first, so that a refusal changes nothing
        let mut new_ch: [Option<Channel>; MAX_DOF] = [None; MAX_DOF];
        if self.cfg.law.is_algorithm1() {
            for (i, slot) in new_ch.iter_mut().enumerate().take(n1) {
                if (g.wm[i], g.alpha[i], g.beta[i]) == (cur.wm[i], cur.alpha[i], cur.beta[i]) {
                    continue;
                }
                let field = if bad(g.wm[i]) { "wm" } else if !(g.alpha[i] > 1.0) { "alpha" } else { "beta" };
                *slot = Some(Channel::new(&channel_config(&self.cfg, i, g.wm[i], g.alpha[i], g.beta[i])).map_err(|_| GainError { field, index: i })?);
            }
        }
        for (slot, ch) in self.law.channels_mut().iter_mut().zip(&new_ch[..n1]) {
            if let Some(c) = ch {
                *slot = *c;
            }
        }
        self.c[..n1].copy_from_slice(&g.c[..n1]);
        for (dst, src) in [(&mut self.cfg.c, &g.c), (&mut self.cfg.wm, &g.wm), (&mut self.cfg.alpha, &g.alpha), (&mut self.cfg.beta, &g.beta)] {
            for (d, s) in dst.iter_mut().zip(&src[..n1]) {
                *d = *s;
            }
        }
        self.cfg.k2 = g.k2;
        Ok(true)
    }
}

#[cfg(test)]
#[path = "controller_tests.rs"]
mod tests;
