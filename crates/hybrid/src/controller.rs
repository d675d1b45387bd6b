//! The hybrid force/position controller step (paper §4 and §4.1).
//!
//! Sampling order (ALGORITHM.md §5): read q, q', λ at t_k; compute s1, s2; compute
//! v1 (position law on s1) and v2 (force law on s2); integrate τ1 += T·v1, τ2 += T·v2
//! (with limits and anti-windup); output τ and hold it for the period.
//!
//! * Known J (§4, eq. 16–18): τ = H⁺(q_k)·τ1 + Jᵀ(q_k)·τ2; then M*·q1'' = θ1 + τ1 and
//!   λ = θ2 − Z H⁺ τ1 − τ2, hence λ' = ψ2 − Z H⁺ v1 − v2 and the stabilising force law is
//!   **v2 = +K2·sign(λ − λd)** (ALGORITHM.md §5; the "natural" −K2 is positive feedback).
//! * Uncertain J (§4.1, eq. 19–23): τ1, τ2 are the joint torques of q1 and q2; on s1 = 0,
//!   λ' = φ3 − J2⁻ᵀ·τ2' (eq. 23), so **v2 = +K2·sign(J2)·sign(λ − λd)**. No model is
//!   evaluated in the step.
//! * Position law: s1 = e1' + c·e1 with e1 = q1 − q1d(t); s1'' = M*⁻¹·v1 + (bounded)
//!   (B11 = M*⁻¹, positive definite, so the smc laws' "+d" convention holds without a sign
//!   flip). Algorithm 1 per component (direct, the default) or its observer variant; the
//!   baselines (first-order, super-twisting) output the torque offset directly:
//!   τ1 = τ1(start) + u(s1).
use arm::{compute_gravity, compute_tool_jacobian, Data, Model, Plane};
use smc::{FirstOrderParams, LawConfig, MultiLaw, ObserverParams, SuboptimalParams, SuperTwistingParams};

use crate::config::{field_err, ConfigError, ControllerConfig, Law, Mode, Start, MAX_DOF};
use crate::plan::{Plan, PlanError, Reference};
use crate::setpoint::Setpoint;

/// One sample of the sensors.
#[derive(Debug, Clone, Copy)]
pub struct Measurement<'a> {
    /// Time (s), monotonic.
    pub t: f64,
    /// Joint positions (rad), controller joint order.
    pub q: &'a [f64],
    /// Joint velocities (rad/s).
    pub v: &'a [f64],
    /// Measured normal force (N, > 0 pressing).
    pub lambda: f64,
    /// Measured joint efforts (N·m), needed for `start: measured_effort`.
    pub effort: Option<&'a [f64]>,
}

/// Why a step (or start) was refused. Nothing is written to `tau_out` then.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum StepError {
    #[error("controller not started (call start first)")]
    NotStarted,
    #[error("{what} has length {got}, expected {expected}")]
    BadLength { what: &'static str, got: usize, expected: usize },
    #[error("{what} is not finite")]
    NonFinite { what: &'static str },
    #[error("time went backwards or did not advance")]
    BadTime,
    #[error("setpoint rejected: {0}")]
    Setpoint(PlanError),
    #[error("start: measured_effort needs Measurement::effort")]
    MissingEffort,
    #[error("start: gravity_hold needs the arm model")]
    NeedsModel,
}

/// Reaching or sliding (max_i |s1_i| below `sliding_threshold`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Phase {
    #[default]
    Reaching,
    Sliding,
}

/// Snapshot written by every accepted step (fixed capacity, `Copy`).
#[derive(Debug, Clone, Copy, Default)]
pub struct Diagnostics {
    pub t: f64,
    pub n: usize,
    pub n1: usize,
    /// s1 = e1' + c·e1 (rad/s), n − 1 entries.
    pub s1: [f64; MAX_DOF],
    /// Last singular-point value per channel (z1M / eM), NaN for laws without one.
    pub e_m: [f64; MAX_DOF],
    /// s2 = λ − λd (N).
    pub s2: f64,
    pub lambda: f64,
    pub lambda_d: f64,
    pub q1d: [f64; MAX_DOF],
    pub q1d_dot: [f64; MAX_DOF],
    /// Joint torques output (N·m), n entries.
    pub tau: [f64; MAX_DOF],
    /// τ' = (τ_k − τ_{k−1})/T per joint (N·m/s): the switching signal.
    pub tau_dot: [f64; MAX_DOF],
    /// Law outputs: v1 (n − 1) and v2.
    pub v1: [f64; MAX_DOF],
    pub v2: f64,
    /// The integrator states τ1 (n − 1) and τ2.
    pub tau1: [f64; MAX_DOF],
    pub tau2: f64,
    pub phase: Phase,
    /// Joints at a torque or torque-rate limit this step.
    pub saturated: [bool; MAX_DOF],
    /// J2 used (known J: computed; uncertain J: sign_j2).
    pub j2: f64,
    pub contact: bool,
    /// Per s1 channel: the declared-bounds gain condition holds (false if not checked).
    pub gain_condition_holds: [bool; MAX_DOF],
    /// All gain conditions checked and holding.
    pub gains_certified: bool,
    pub steps: u64,
    pub rejected: u64,
}

/// The controller. Construct with [`Controller::new`], then [`Controller::start`], then
/// [`Controller::step`] every period.
pub struct Controller {
    cfg: ControllerConfig,
    model: Option<(Model, Data)>,
    plane: Plane,
    n: usize,
    n1: usize,
    q2: usize,
    q1_idx: [usize; MAX_DOF],
    c: [f64; MAX_DOF],
    law: MultiLaw,
    integrated: bool,
    k2: f64,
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
    report: crate::gains::GainCheck,
    // known-J scratch: A = [H⁺ | Jᵀ] (n×n, column k < n1 = H⁺ column, column n1 = Jᵀ)
    a_cols: [[f64; MAX_DOF]; MAX_DOF],
    jrow: [f64; MAX_DOF],
}

fn sign(x: f64) -> f64 {
    smc::sign(x)
}

impl Controller {
    /// Build from a validated config. `model` is required in known-J mode, for
    /// `start: gravity_hold` and for setpoints on the plane (IK); the uncertain-J step
    /// never evaluates it.
    pub fn new(cfg: ControllerConfig, model: Option<Model>, plane: Plane) -> Result<Controller, ConfigError> {
        cfg.validate()?;
        let n = cfg.n();
        let n1 = n - 1;
        let q2 = cfg.q2_index().expect("validated");
        if cfg.mode == Mode::KnownJ && model.is_none() {
            return Err(field_err("mode", "known_j needs the arm model", "uncertain_j without a model"));
        }
        if let Some(m) = &model {
            if m.joint_names() != cfg.joint_names.as_slice() {
                return Err(ConfigError::Model(format!(
                    "model joints {:?} differ from joint_names {:?} (same names, same order required)",
                    m.joint_names(),
                    cfg.joint_names
                )));
            }
        }
        let mut q1_idx = [0usize; MAX_DOF];
        let mut k = 0;
        for j in 0..n {
            if j != q2 {
                q1_idx[k] = j;
                k += 1;
            }
        }
        let guard = |i: usize| cfg.noise_guard.get(i).copied().unwrap_or(0.0);
        let mut cfgs = [LawConfig::FirstOrder(FirstOrderParams { k: 1.0, phi: 0.0 }); MAX_DOF];
        let mut integrated = true;
        for i in 0..n1 {
            let alg = SuboptimalParams::new(cfg.wm[i], cfg.alpha[i], cfg.beta[i]).with_guard(guard(i));
            cfgs[i] = match cfg.law {
                Law::SecondOrder => LawConfig::SecondOrder(alg),
                Law::SecondOrderObserver => {
                    let o = cfg.observer.as_ref().expect("validated");
                    LawConfig::Observer(ObserverParams { alg, p: o.p[i], gamma: o.gamma[i], cz: o.cz[i] })
                }
                Law::FirstOrder { boundary_layer } => {
                    integrated = false;
                    LawConfig::FirstOrder(FirstOrderParams { k: cfg.first_order_gain[i], phi: boundary_layer })
                }
                Law::SuperTwisting => {
                    integrated = false;
                    let s = cfg.super_twisting.as_ref().expect("validated");
                    LawConfig::SuperTwisting(SuperTwistingParams::new(s.k1[i], s.k2[i]))
                }
            };
        }
        let law = MultiLaw::new(&cfgs[..n1]).map_err(|e| field_err("law", e.to_string(), "see smc parameter ranges"))?;
        let k2 = if integrated { cfg.k2 } else { cfg.first_order_k2.unwrap_or(cfg.k2) };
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
        let model = model.map(|m| {
            let d = Data::new(&m);
            (m, d)
        });
        Ok(Controller {
            plan: Plan::hold(n1, &[0.0; MAX_DOF], 0.0),
            cfg,
            model,
            plane,
            n,
            n1,
            q2,
            q1_idx,
            c,
            law,
            integrated,
            k2,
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
            a_cols: [[0.0; MAX_DOF]; MAX_DOF],
            jrow: [0.0; MAX_DOF],
        })
    }

    /// The configuration.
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

    /// The wrapped report with per-channel verdicts.
    pub fn gain_check(&self) -> &crate::gains::GainCheck {
        &self.report
    }

    /// Whether [`Controller::start`] succeeded.
    pub fn is_started(&self) -> bool {
        self.started
    }

    pub(crate) fn n1_live(&self) -> usize {
        self.n1
    }

    /// Installs validated live gains (`crate::live`): the rebuilt channels, c, K2 and the
    /// configuration's copies. Integrators, reference and torque are untouched.
    pub(crate) fn apply_live_gains(&mut self, g: &crate::live::LiveGains, new_ch: &[Option<smc::Channel>]) {
        let n1 = self.n1;
        for (slot, ch) in self.law.channels_mut().iter_mut().zip(new_ch) {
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
        self.k2 = if self.integrated { g.k2 } else { self.cfg.first_order_k2.unwrap_or(g.k2) };
    }

    fn check_measurement(&self, m: &Measurement) -> Result<(), StepError> {
        let n = self.n;
        if m.q.len() != n {
            return Err(StepError::BadLength { what: "q", got: m.q.len(), expected: n });
        }
        if m.v.len() != n {
            return Err(StepError::BadLength { what: "v", got: m.v.len(), expected: n });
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
        if let Some(e) = m.effort {
            if e.len() != n {
                return Err(StepError::BadLength { what: "effort", got: e.len(), expected: n });
            }
        }
        Ok(())
    }

    /// Known J: A(q) = [H⁺ | Jᵀ] at q (columns), from the model (FK + Jacobian only).
    /// H = [I; −J1/J2] (q2 row), HᵀH = I + h hᵀ with h = −J1/J2, so by Sherman–Morrison
    /// (HᵀH)⁻¹ = I − h hᵀ/(1 + hᵀh) and H⁺ = H (HᵀH)⁻¹ (eq. 16).
    fn update_known_j(&mut self, q: &[f64]) -> f64 {
        let (n, n1, q2) = (self.n, self.n1, self.q2);
        let (model, data) = self.model.as_mut().expect("known-J has a model");
        compute_tool_jacobian(model, data, q);
        let nrm = self.plane.normal;
        for c in 0..n {
            let j = &data.tool_jacobian;
            self.jrow[c] = nrm.x * j[(0, c)] + nrm.y * j[(1, c)] + nrm.z * j[(2, c)];
        }
        let j2 = self.jrow[q2];
        let mut h = [0.0; MAX_DOF];
        let mut hh = 0.0;
        for k in 0..n1 {
            h[k] = -self.jrow[self.q1_idx[k]] / j2;
            hh += h[k] * h[k];
        }
        // column k of H (HᵀH)⁻¹ = H (e_k − h h_k/(1+hh)) : entries on q1 rows: e_k − h h_k/(1+hh);
        // on the q2 row: hᵀ(e_k − h h_k/(1+hh)) = h_k − hh·h_k/(1+hh) = h_k/(1+hh).
        for k in 0..n1 {
            let col = &mut self.a_cols[k];
            for r in 0..n1 {
                let e = if r == k { 1.0 } else { 0.0 };
                col[self.q1_idx[r]] = e - h[r] * h[k] / (1.0 + hh);
            }
            col[q2] = h[k] / (1.0 + hh);
        }
        let jt = &mut self.a_cols[n1];
        jt[..n].copy_from_slice(&self.jrow[..n]);
        j2
    }

    /// τ = A x (known J) for x = [x1; x2].
    fn map_known(&self, x1: &[f64; MAX_DOF], x2: f64, tau: &mut [f64; MAX_DOF]) {
        for (r, t) in tau.iter_mut().enumerate().take(self.n) {
            let mut s = self.a_cols[self.n1][r] * x2;
            for k in 0..self.n1 {
                s += self.a_cols[k][r] * x1[k];
            }
            *t = s;
        }
    }

    /// x = A⁻¹ τ = [Hᵀτ; J τ/(J Jᵀ)] (Hᵀ H⁺ = I, Hᵀ Jᵀ = 0, J H⁺ = 0).
    fn unmap_known(&self, tau: &[f64; MAX_DOF], x1: &mut [f64; MAX_DOF], x2: &mut f64) {
        let (n, n1, q2) = (self.n, self.n1, self.q2);
        let j2 = self.jrow[q2];
        for k in 0..n1 {
            let hk = -self.jrow[self.q1_idx[k]] / j2;
            x1[k] = tau[self.q1_idx[k]] + hk * tau[q2];
        }
        let jj: f64 = self.jrow[..n].iter().map(|x| x * x).sum();
        let jt: f64 = (0..n).map(|r| self.jrow[r] * tau[r]).sum();
        *x2 = jt / jj;
    }

    /// Bumpless start: integrators from the gravity-holding torque g(q0) of the nominal
    /// model (so λ(0) ≈ 0 when resting on the plane) or from the measured effort; the
    /// reference holds q1(0) with λd = max(λ(0), 0) until the first setpoint arrives. Allocation-free.
    pub fn start(&mut self, m: &Measurement) -> Result<(), StepError> {
        if let Err(e) = self.check_measurement(m) {
            self.diag.rejected += 1;
            return Err(e);
        }
        let n = self.n;
        let mut tau0 = [0.0; MAX_DOF];
        match self.cfg.start {
            Start::GravityHold => {
                let Some((model, data)) = self.model.as_mut() else {
                    self.diag.rejected += 1;
                    return Err(StepError::NeedsModel);
                };
                let g = compute_gravity(model, data, m.q);
                for i in 0..n {
                    tau0[i] = g[i];
                }
            }
            Start::MeasuredEffort => {
                let Some(e) = m.effort else {
                    self.diag.rejected += 1;
                    return Err(StepError::MissingEffort);
                };
                if !e.iter().all(|x| x.is_finite()) {
                    self.diag.rejected += 1;
                    return Err(StepError::NonFinite { what: "effort" });
                }
                tau0[..n].copy_from_slice(e);
            }
        }
        for i in 0..n {
            tau0[i] = tau0[i].clamp(-self.tau_max[i], self.tau_max[i]);
        }
        if self.cfg.mode == Mode::KnownJ {
            self.update_known_j(m.q);
            let (mut x1, mut x2) = ([0.0; MAX_DOF], 0.0);
            self.unmap_known(&tau0, &mut x1, &mut x2);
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
    /// call). Allocation-free and panic-free; on error `tau_out` is untouched and the
    /// rejection is counted in [`Diagnostics::rejected`].
    pub fn step(&mut self, m: &Measurement, sp: &Setpoint, tau_out: &mut [f64]) -> Result<(), StepError> {
        let r = self.step_inner(m, sp, tau_out);
        if r.is_err() {
            self.diag.rejected += 1;
        }
        r
    }

    fn step_inner(&mut self, m: &Measurement, sp: &Setpoint, tau_out: &mut [f64]) -> Result<(), StepError> {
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

        // setpoint change → plan (IK only here, with the model)
        if self.active_sp.as_ref() != Some(sp) {
            if self.rejected_sp.as_ref() == Some(sp) {
                return Err(StepError::Setpoint(PlanError::Invalid));
            }
            let mut now = Reference::default();
            self.plan.eval(m.t, &mut now);
            let model = self.model.as_mut().map(|(a, b)| (&*a, b));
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
        let j2 = if self.cfg.mode == Mode::KnownJ { self.update_known_j(m.q) } else { self.cfg.sign_j2 };
        let v2 = match self.cfg.mode {
            Mode::KnownJ => self.k2 * sign(s2),
            Mode::UncertainJ => self.k2 * self.cfg.sign_j2 * sign(s2),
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
                self.map_known(&x1, x2, &mut tau);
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
                    self.unmap_known(&tau, &mut x1, &mut x2);
                }
            }
        }
        if !self.integrated {
            // the baselines keep their own state; only the force integrator persists
            x1 = self.x1;
        }
        for i in 0..n {
            if !tau[i].is_finite() {
                return Err(StepError::NonFinite { what: "computed torque" });
            }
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
}

#[cfg(test)]
mod tests {
    use super::*;
    fn paper_cfg(mode: Mode) -> ControllerConfig {
        ControllerConfig::paper_arm4(mode, Law::SecondOrder)
    }
    use arm::{compute_all_terms, compute_reduced, Partition, PlaneTerms, Reduced};

    fn model() -> Model {
        Model::from_urdf_file(concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf"), "tool0").unwrap()
    }
    fn plane() -> Plane {
        Plane::new(nalgebra::Vector3::z(), 0.05).unwrap()
    }
    const Q: [f64; 4] = [0.1, -0.525, 1.653, -0.128];

    /// The decoupling matrix A = [H⁺ | Jᵀ] (eq. 16) against arm's reduced quantities
    /// (an independent implementation: Cholesky-based H, H⁺ from the partition), and
    /// A⁻¹ A = I.
    #[test]
    fn known_j_decoupling_matches_arm_reduced_quantities() {
        let m = model();
        let mut c = Controller::new(paper_cfg(Mode::KnownJ), Some(m.clone()), plane()).unwrap();
        let j2 = c.update_known_j(&Q);
        let mut d = Data::new(&m);
        compute_all_terms(&m, &mut d, &Q, &[0.0; 4]);
        let mut pt = PlaneTerms::new(&m);
        plane().terms(&d, &mut pt);
        let part = Partition::new(&m, "shoulder").unwrap();
        let mut red = Reduced::new(&m, 1);
        compute_reduced(&m, &d, &pt, &part, &[0.0; 4], &mut red);
        assert!((j2 - red.j2).abs() < 1e-12);
        for k in 0..3 {
            for r in 0..4 {
                assert!((c.a_cols[k][r] - red.h_pinv[(r, k)]).abs() < 1e-12, "H+ [{r},{k}]");
            }
        }
        for r in 0..4 {
            assert!((c.a_cols[3][r] - pt.jacobian[r]).abs() < 1e-12);
        }
        // round trip x → τ → x
        let x1 = [0.3, -1.2, 0.7, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut tau = [0.0; MAX_DOF];
        c.map_known(&x1, 2.5, &mut tau);
        let (mut y1, mut y2) = ([0.0; MAX_DOF], 0.0);
        c.unmap_known(&tau, &mut y1, &mut y2);
        for k in 0..3 {
            assert!((x1[k] - y1[k]).abs() < 1e-12);
        }
        assert!((y2 - 2.5).abs() < 1e-12);
    }

    fn meas<'a>(t: f64, q: &'a [f64], v: &'a [f64], lambda: f64) -> Measurement<'a> {
        Measurement { t, q, v, lambda, effort: None }
    }

    /// ALGORITHM.md §5: v2 = +K2·sign(λ − λd) (known J), +K2·sign(J2)·sign(λ − λd)
    /// (uncertain J); and the physical effect: too much force → the shoulder torque moves
    /// so as to press less (a positive shoulder torque lowers the arm: presses more).
    #[test]
    fn force_loop_sign_and_bumpless_start() {
        for mode in [Mode::UncertainJ, Mode::KnownJ] {
            let m = model();
            let mut d = Data::new(&m);
            let g = compute_gravity(&m, &mut d, &Q).clone();
            let mut c = Controller::new(paper_cfg(mode), Some(m), plane()).unwrap();
            let v = [0.0; 4];
            c.start(&meas(0.0, &Q, &v, 0.0)).unwrap();
            // bumpless: start torque = g(q0)
            for i in 0..4 {
                assert!((c.diagnostics().tau[i] - g[i]).abs() < 1e-12);
            }
            let sp = Setpoint::joint(10.0, &[Q[0], Q[2], Q[3]], 0.0);
            let mut tau = [0.0; 4];
            c.step(&meas(1e-3, &Q, &v, 20.0), &sp, &mut tau).unwrap();
            let dg = &c.diagnostics();
            assert!(dg.s2 > 0.0);
            match mode {
                Mode::UncertainJ => assert_eq!(dg.v2, 30.0 * -1.0),
                Mode::KnownJ => assert_eq!(dg.v2, 30.0),
            }
            // continuity: |Δτ| ≤ T·(largest gain) per joint (uncertain J exactly; known J
            // through the bounded H⁺, Jᵀ entries)
            for i in 0..4 {
                assert!((tau[i] - g[i]).abs() <= 1e-3 * 90.0 * 1.5, "joint {i}: {} vs {}", tau[i], g[i]);
            }
            // shoulder presses less: its torque decreased
            assert!(tau[1] < g[1], "{mode:?}: {} !< {}", tau[1], g[1]);
        }
    }

    /// Anti-windup: a channel saturated in the direction of saturation stops integrating
    /// and leaves the limit on the first reversed step.
    #[test]
    fn anti_windup_stops_at_the_limit_and_recovers_at_once() {
        let mut cfg = paper_cfg(Mode::UncertainJ);
        cfg.start = Start::MeasuredEffort;
        cfg.tau_max = vec![80.0, 1.0, 60.0, 15.0];
        let mut c = Controller::new(cfg, None, plane()).unwrap();
        let v = [0.0; 4];
        let e = [0.0; 4];
        c.start(&Measurement { effort: Some(&e), ..meas(0.0, &Q, &v, 0.0) }).unwrap();
        let sp = Setpoint::joint(10.0, &[Q[0], Q[2], Q[3]], 0.0);
        let mut tau = [0.0; 4];
        // λ ≪ λd: v2 = K2·(−1)·(−1) = +30 → τ_shoulder rises to +1 and stops there
        for k in 1..200 {
            c.step(&meas(k as f64 * 1e-3, &Q, &v, 0.0), &sp, &mut tau).unwrap();
            assert!(tau[1] <= 1.0);
        }
        assert_eq!(tau[1], 1.0);
        assert!(c.diagnostics().saturated[1]);
        assert_eq!(c.diagnostics().tau2, 1.0);
        // reverse: leaves the limit on the first step
        c.step(&meas(0.2, &Q, &v, 50.0), &sp, &mut tau).unwrap();
        assert!((tau[1] - (1.0 - 30.0e-3)).abs() < 1e-12);
    }

    #[test]
    fn uncertain_j_runs_without_a_model_and_refuses_ik_setpoints() {
        let mut cfg = paper_cfg(Mode::UncertainJ);
        cfg.start = Start::MeasuredEffort;
        let mut c = Controller::new(cfg.clone(), None, plane()).unwrap();
        let v = [0.0; 4];
        let e = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(c.start(&meas(0.0, &Q, &v, 0.0)), Err(StepError::MissingEffort));
        c.start(&Measurement { effort: Some(&e), ..meas(0.0, &Q, &v, 0.0) }).unwrap();
        let mut tau = [0.0; 4];
        c.step(&meas(1e-3, &Q, &v, 0.0), &Setpoint::joint(5.0, &[0.0, 1.6, 0.0], 0.5), &mut tau).unwrap();
        let tool = Setpoint { lambda_d: 5.0, target: crate::Target::Tool { x: 0.5, y: 0.0, pitch: 1.0 }, ramp_time: 0.5 };
        assert_eq!(c.step(&meas(2e-3, &Q, &v, 0.0), &tool, &mut tau), Err(StepError::Setpoint(PlanError::NeedsModel)));
        // known J needs the model; gravity hold needs it at start
        assert!(Controller::new(paper_cfg(Mode::KnownJ), None, plane()).is_err());
        let mut c = Controller::new(paper_cfg(Mode::UncertainJ), None, plane()).unwrap();
        assert_eq!(c.start(&meas(0.0, &Q, &v, 0.0)), Err(StepError::NeedsModel));
        // time going backwards is refused
        let mut c = Controller::new(cfg, None, plane()).unwrap();
        c.start(&Measurement { effort: Some(&e), ..meas(1.0, &Q, &v, 0.0) }).unwrap();
        assert_eq!(c.step(&meas(0.5, &Q, &v, 0.0), &Setpoint::joint(5.0, &[0.0; 3], 0.0), &mut tau), Err(StepError::BadTime));
        assert_eq!(c.diagnostics().rejected, 1);
    }
}
