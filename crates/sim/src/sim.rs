//! The [`Simulator`]: zero-order-hold stepping of the constrained arm, contact
//! switching with event location, projection, energy, sensors.

use std::cell::RefCell;

use arm::{Data, Model, Plane};
use nalgebra::Matrix3;

use crate::config::{ContactModel, Integrator, SimConfig};
use crate::delay::DelayLine;
use crate::dynamics::{Dynamics, Mode};
use crate::energy::EnergyWs;
use crate::linalg::dot;
use crate::ode::{dopri_factor, Dopri5, Rk4};
use crate::measurement::{ContactEvents, Measurement};
use crate::rng::Rng;
use crate::SimError;

/// At most this many contact events (lift-off, landing) are handled inside one step;
/// beyond it the step finishes in the current mode (guards against Zeno chattering).
pub const MAX_EVENTS_PER_STEP: usize = 8;
/// Maximum adaptive sub-steps inside one `dt`.
const MAX_SUBSTEPS: usize = 200_000;

/// Simulator of the constrained arm (paper eq. 14); see the crate documentation.
pub struct Simulator {
    cfg: SimConfig,
    n: usize,
    dynm: Dynamics,
    rk4: Rk4,
    dp: Dopri5,
    x: Vec<f64>,
    x_new: Vec<f64>,
    x_try: Vec<f64>,
    x_best: Vec<f64>,
    x_save: Vec<f64>,
    k1: Vec<f64>,
    k7: Vec<f64>,
    tau: Vec<f64>,
    tau_save: Vec<f64>,
    t: f64,
    mode: Mode,
    unilateral_tol: Option<f64>,
    lambda: f64,
    h_adapt: f64,
    events: ContactEvents,
    last_impulse: f64,
    // sensors
    rng: Rng,
    delay: DelayLine,
    rec: Vec<f64>,
    tool_r_sensor: Matrix3<f64>,
    // energy reference
    q_ref: Vec<f64>,
    energy_ws: RefCell<EnergyWs>,
}

impl Simulator {
    /// Build the plant from the nominal `model` and `cfg.plant` (mass/inertia scaling,
    /// tool payload, friction), with the contact plane `plane`. The state is all zeros
    /// until [`Simulator::reset`].
    pub fn new(model: &Model, plane: Plane, cfg: SimConfig) -> Result<Simulator, SimError> {
        let n = model.nv();
        if n == 0 {
            return Err(SimError::Config("model has no actuated joint".into()));
        }
        cfg.validate(n, &plane)?;
        let (stiffness, damping, mode, unilateral_tol) = match cfg.contact {
            ContactModel::Bilateral => (0.0, 0.0, Mode::Constrained, None),
            ContactModel::Unilateral { landing_tolerance_m } => (0.0, 0.0, Mode::Constrained, Some(landing_tolerance_m)),
            ContactModel::Compliant { stiffness, damping } => (stiffness, damping, Mode::Compliant, None),
        };
        let p = &cfg.plant;
        let s = &cfg.sensors;
        let (plant, viscous, coulomb) = p.build(model)?;
        let (ba, bb) = (cfg.baumgarte_alpha, cfg.baumgarte_beta);
        let dynm = Dynamics::new(plant, plane, viscous, coulomb, p.coulomb_smoothing, ba, bb, stiffness, damping);
        let cap = if s.delay_s > 0.0 { (s.delay_s / cfg.dt).ceil() as usize + 2 } else { 1 };
        let width = 2 * n + 12;
        let energy_ws = RefCell::new(EnergyWs { data: Data::new(&dynm.model), qs: vec![0.0; n] });
        let z = || vec![0.0; 2 * n];
        let mut sim = Simulator {
            n,
            dynm,
            rk4: Rk4::new(2 * n),
            dp: Dopri5::new(2 * n),
            x: z(),
            x_new: z(),
            x_try: z(),
            x_best: z(),
            x_save: z(),
            k1: z(),
            k7: z(),
            tau: vec![0.0; n],
            tau_save: vec![0.0; n],
            t: 0.0,
            mode,
            unilateral_tol,
            lambda: 0.0,
            h_adapt: cfg.dt,
            events: ContactEvents::cleared(),
            last_impulse: 0.0,
            rng: Rng::new(cfg.seed),
            delay: DelayLine::new(width, cap),
            rec: vec![0.0; width],
            tool_r_sensor: arm::rpy_matrix(s.sensor_frame_rotation_rpy),
            q_ref: vec![0.0; n],
            energy_ws,
            cfg,
        };
        sim.dynm.eval(&sim.x).map_err(|_| SimError::Numerical("model evaluation failed at q = 0"))?;
        sim.record();
        Ok(sim)
    }

    /// Number of joints.
    pub fn nv(&self) -> usize {
        self.n
    }
    /// The configuration in use.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }
    /// The plant model (nominal model with the plant deviations applied).
    pub fn plant_model(&self) -> &Model {
        &self.dynm.model
    }
    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// Joint positions (rad).
    pub fn q(&self) -> &[f64] {
        &self.x[..self.n]
    }
    /// Joint velocities (rad/s).
    pub fn v(&self) -> &[f64] {
        &self.x[self.n..]
    }
    /// The true normal contact force λ (N) at the current state with the torque of the
    /// last step held: the multiplier of eq. (14), `M q'' + C q' + g = τ + Jᵀλ`, > 0
    /// while the tool presses onto the plane. 0 in free flight and right after reset.
    /// Compliant contact: the penalty force.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }
    /// Whether the tool touches the plane (always true for bilateral; compliant: Φ < 0).
    pub fn in_contact(&self) -> bool {
        match self.mode {
            Mode::Constrained => true,
            Mode::Free => false,
            Mode::Compliant => self.dynm.phi < 0.0,
        }
    }
    /// Constraint residuals (|Φ| in m, |J q'| in m/s) at the current state. In free flight
    /// or compliant contact these are the tool's height and normal speed, not errors.
    pub fn residuals(&self) -> (f64, f64) {
        (self.dynm.phi.abs(), self.dynm.phid.abs())
    }
    /// Signed Φ(q) (m), > 0 above the plane.
    pub fn phi(&self) -> f64 {
        self.dynm.phi
    }
    /// Tool position (world, m) at the current state.
    pub fn tool_position(&self) -> [f64; 3] {
        let p = self.dynm.data.tool_position;
        [p[0], p[1], p[2]]
    }
    /// Contact event counters since the last reset.
    pub fn contact_events(&self) -> ContactEvents {
        self.events
    }
    /// Magnitude of the last landing impulse (N·s) along the normal.
    pub fn last_impulse(&self) -> f64 {
        self.last_impulse
    }
    /// The plant's joint friction torque τ_f(q') at the current state (N·m).
    pub fn friction_torque(&self) -> &[f64] {
        &self.dynm.fric
    }

    /// Kinetic + potential energy of the plant (J). The potential is measured from the
    /// configuration at the last [`Simulator::reset`]: `V(q) = ∫ g(s)ᵀ ds` along the
    /// straight joint-space segment from `q_reset` to `q` (g = ∂V/∂q is the gravity
    /// torque), by composite 8-point Gauss–Legendre quadrature (≈ 1e-14 relative). Not
    /// a hot path: it allocates nothing but costs ~8–100 gravity evaluations.
    pub fn energy(&self) -> f64 {
        let n = self.n;
        let ke = self.dynm.kinetic(&self.x[n..]);
        let mut ws = self.energy_ws.borrow_mut();
        let EnergyWs { data, qs } = &mut *ws;
        ke + crate::energy::potential(&self.dynm.model, data, qs, &self.q_ref, &self.x[..n])
    }

    /// Set the state. For rigid contact (bilateral; unilateral when Φ(q0) ≤ the landing
    /// tolerance) q0 and v0 are first put on the manifold Φ = 0, J q' = 0 by changing only
    /// one joint (`cfg.reset_joint`, default the joint with the largest |∂Φ/∂q_i|):
    /// Newton on Φ for its position, then its velocity from J q' = 0. Clears the event
    /// counters, the sensor history, λ (0 until the first step) and restarts time at 0.
    pub fn reset(&mut self, q0: &[f64], v0: &[f64]) -> Result<(), SimError> {
        let n = self.n;
        for (what, s) in [("q0", q0), ("v0", v0)] {
            if s.len() != n {
                return Err(SimError::StateLength { what, expected: n, got: s.len() });
            }
            if let Some(index) = s.iter().position(|z| !z.is_finite()) {
                return Err(SimError::StateNotFinite { what, index });
            }
        }
        let mut x = vec![0.0; 2 * n];
        x[..n].copy_from_slice(q0);
        x[n..].copy_from_slice(v0);
        self.dynm.eval(&x)?;
        let mode = match self.cfg.contact {
            ContactModel::Bilateral => Mode::Constrained,
            ContactModel::Compliant { .. } => Mode::Compliant,
            ContactModel::Unilateral { landing_tolerance_m } => {
                if self.dynm.phi <= landing_tolerance_m {
                    Mode::Constrained
                } else {
                    Mode::Free
                }
            }
        };
        if mode == Mode::Constrained {
            let j = match self.cfg.reset_joint {
                Some(j) => j,
                None => (0..n)
                    .max_by(|&a, &b| self.dynm.jrow[a].abs().total_cmp(&self.dynm.jrow[b].abs()))
                    .unwrap_or(0),
            };
            let mut ok = false;
            for _ in 0..50 {
                let jj = self.dynm.jrow[j];
                if !(jj.abs() > 1e-9) {
                    return Err(SimError::Projection("∂Φ/∂q of the reset joint is ~0"));
                }
                if self.dynm.phi.abs() <= 1e-15 {
                    ok = true;
                    break;
                }
                x[j] -= self.dynm.phi / jj;
                self.dynm.eval(&x)?;
            }
            if !ok {
                return Err(SimError::Projection("Newton on Φ did not converge at reset"));
            }
            let jv = dot(&self.dynm.jrow, &x[n..]);
            x[n + j] -= jv / self.dynm.jrow[j];
            self.dynm.eval(&x)?;
        }
        self.x.copy_from_slice(&x);
        self.mode = mode;
        self.t = 0.0;
        self.lambda = 0.0;
        self.tau.iter_mut().for_each(|z| *z = 0.0);
        self.h_adapt = self.cfg.dt;
        self.events = ContactEvents::cleared();
        self.last_impulse = 0.0;
        self.q_ref.copy_from_slice(&x[..n]);
        self.delay.clear();
        self.record();
        Ok(())
    }

    /// Advance one `dt` with `tau` (N·m) held constant (zero-order hold). A torque of the
    /// wrong length or with a NaN/Inf component is refused with the state untouched; so
    /// is a numerical failure during the step (the state is rolled back).
    pub fn step(&mut self, tau: &[f64]) -> Result<(), SimError> {
        self.check_tau(tau)?;
        self.step_unchecked(tau)
    }

    /// Steps of `dt` with `tau` held, as many as fit in `duration` (rounded to the nearest
    /// whole number of steps within 1e-9 relative).
    pub fn advance(&mut self, tau: &[f64], duration: f64) -> Result<(), SimError> {
        self.check_tau(tau)?;
        if !(duration.is_finite() && duration >= 0.0) {
            return Err(SimError::BadDuration);
        }
        let steps = (duration / self.cfg.dt * (1.0 + 1e-9)).floor() as u64;
        for _ in 0..steps {
            self.step_unchecked(tau)?;
        }
        Ok(())
    }

    /// A sensor reading (noise, bias, delay; seeded). Allocation-free.
    pub fn measure(&mut self, out: &mut Measurement) {
        let n = self.n;
        let sc = &self.cfg.sensors;
        let target = self.t - sc.delay_s;
        let (stamp, rec) = match self.delay.at_or_before(target, 1e-9 * self.cfg.dt) {
            Some(s) => s,
            None => return,
        };
        out.t = stamp;
        let nn = n.min(out.q.len()).min(out.v.len());
        for i in 0..nn {
            out.q[i] = rec[i] + self.rng.gauss(sc.q_noise_std);
        }
        for i in 0..nn {
            out.v[i] = rec[n + i] + self.rng.gauss(sc.v_noise_std);
        }
        let f = &rec[2 * n..2 * n + 3];
        let r = &rec[2 * n + 3..2 * n + 12]; // world_R_sensor row-major
        for a in 0..3 {
            // sensor_R_world = world_R_sensorᵀ: f_s[a] = Σ_b R[b][a] f_w[b]
            let fs = r[a] * f[0] + r[3 + a] * f[1] + r[6 + a] * f[2];
            out.force[a] = fs + sc.force_bias[a] + self.rng.gauss(sc.force_noise_std);
        }
        for a in 0..3 {
            out.torque[a] = self.rng.gauss(sc.torque_noise_std);
        }
        for a in 0..3 {
            for b in 0..3 {
                out.frame_rotation[a][b] = r[3 * a + b];
            }
        }
    }

    fn check_tau(&self, tau: &[f64]) -> Result<(), SimError> {
        if tau.len() != self.n {
            return Err(SimError::TorqueLength { expected: self.n, got: tau.len() });
        }
        if let Some(index) = tau.iter().position(|z| !z.is_finite()) {
            return Err(SimError::TorqueNotFinite { index });
        }
        Ok(())
    }

    fn step_unchecked(&mut self, tau: &[f64]) -> Result<(), SimError> {
        self.x_save.copy_from_slice(&self.x);
        self.tau_save.copy_from_slice(&self.tau);
        let (t0, mode0, lam0, h0, ev0, imp0) = (self.t, self.mode, self.lambda, self.h_adapt, self.events, self.last_impulse);
        self.tau.copy_from_slice(tau);
        match self.step_inner() {
            Ok(()) => {
                self.t = t0 + self.cfg.dt;
                self.record();
                Ok(())
            }
            Err(e) => {
                self.x.copy_from_slice(&self.x_save);
                self.tau.copy_from_slice(&self.tau_save);
                self.t = t0;
                self.mode = mode0;
                self.lambda = lam0;
                self.h_adapt = h0;
                self.events = ev0;
                self.last_impulse = imp0;
                let _ = self.dynm.eval(&self.x);
                Err(e)
            }
        }
    }

    /// Stage-1 derivative k1 at `self.x` (terms already evaluated there) in the current
    /// mode; returns λ.
    fn k1_at_x(&mut self) -> Result<f64, SimError> {
        let n = self.n;
        self.k1[..n].copy_from_slice(&self.x[n..]);
        self.dynm.solve(&self.tau, self.mode, &mut self.k1[n..])
    }

    /// One trial integration from `self.x` (with `self.k1`) over `h` into `x_out`;
    /// terms end up evaluated at `x_out`; returns (λ at x_out, error norm (RK45)).
    fn trial(&mut self, h: f64, into_try: bool) -> Result<(f64, f64), SimError> {
        let Simulator { dynm, rk4, dp, x, x_new, x_try, k1, k7, tau, mode, cfg, n, .. } = self;
        let out = if into_try { x_try } else { x_new };
        let mode = *mode;
        let n = *n;
        let mut f = |xs: &[f64], dx: &mut [f64]| dynm.deriv(xs, tau, mode, dx).map(|_| ());
        match cfg.integrator {
            Integrator::Rk4 => {
                rk4.step(x, k1, h, &mut f, out)?;
                dynm.eval(out)?;
                let lam = dynm.solve(tau, mode, &mut k7[n..])?;
                Ok((lam, 0.0))
            }
            Integrator::Rk45 { rtol, atol } => {
                let err = dp.try_step(x, k1, h, rtol, atol, &mut f, out, k7)?;
                // the last evaluation was at `out`: λ there (same solve as k7's)
                let lam = dynm.solve(tau, mode, &mut k7[n..])?;
                Ok((lam, err))
            }
        }
    }

    fn event_value(&self, lam: f64) -> f64 {
        match self.mode {
            Mode::Constrained => lam,
            Mode::Free => self.dynm.phi,
            Mode::Compliant => 1.0,
        }
    }

    fn step_inner(&mut self) -> Result<(), SimError> {
        let dt = self.cfg.dt;
        let mut rem = dt;
        let mut nevents = 0usize;
        let mut substeps = 0usize;
        let unilateral = self.unilateral_tol.is_some();
        // Landing triggers below −tol/2 (then is located to |Φ| ≤ tol): right after a
        // lift-off Φ ≈ 0 and round-off alone must not fake a landing.
        let tol_land = self.unilateral_tol.unwrap_or(0.0);
        while rem > dt * 1e-12 {
            substeps += 1;
            if substeps > MAX_SUBSTEPS {
                return Err(SimError::StepSize { t: self.t + (dt - rem) });
            }
            // ---- start-of-interval mode checks (unilateral)
            let mut lam0 = self.k1_at_x()?;
            if unilateral && nevents < MAX_EVENTS_PER_STEP {
                if self.mode == Mode::Constrained && lam0 < 0.0 {
                    self.mode = Mode::Free;
                    self.events.lift_offs += 1;
                    self.events.last_lift_off_t = self.t + (dt - rem);
                    nevents += 1;
                    lam0 = self.k1_at_x()?;
                } else if self.mode == Mode::Free && self.dynm.phi < -0.5 * tol_land {
                    self.land()?;
                    self.events.last_landing_t = self.t + (dt - rem);
                    nevents += 1;
                    continue;
                }
            }
            let g0 = match self.mode {
                Mode::Constrained => lam0,
                Mode::Free => self.dynm.phi,
                Mode::Compliant => 1.0,
            };
            // ---- trial step
            let (h, lam1) = match self.cfg.integrator {
                Integrator::Rk4 => {
                    let (lam1, _) = self.trial(rem, false)?;
                    (rem, lam1)
                }
                Integrator::Rk45 { .. } => {
                    let mut h = self.h_adapt.min(rem);
                    loop {
                        let clamped = h < self.h_adapt;
                        let (lam1, err) = self.trial(h, false)?;
                        let fac = dopri_factor(err);
                        if err <= 1.0 {
                            if !(clamped && fac >= 1.0) {
                                self.h_adapt = h * fac;
                            }
                            break (h, lam1);
                        }
                        h *= fac.min(0.9);
                        self.h_adapt = h;
                        if !(h > 1e-14 * dt.max(1e-3)) {
                            return Err(SimError::StepSize { t: self.t + (dt - rem) });
                        }
                    }
                }
            };
            // ---- event detection at the end of the trial step
            let g1 = self.event_value(lam1);
            let triggered = match self.mode {
                Mode::Constrained => g1 < 0.0,
                Mode::Free => g1 < -0.5 * tol_land,
                Mode::Compliant => false,
            };
            if unilateral && nevents < MAX_EVENTS_PER_STEP && triggered {
                let s = self.locate_event(h, g0, g1)?; // x_best holds the state at the event
                self.x.copy_from_slice(&self.x_best);
                rem -= s;
                nevents += 1;
                self.dynm.eval(&self.x)?;
                let t_ev = self.t + (dt - rem);
                match self.mode {
                    Mode::Constrained => {
                        self.mode = Mode::Free;
                        self.events.lift_offs += 1;
                        self.events.last_lift_off_t = t_ev;
                    }
                    Mode::Free => {
                        self.land()?;
                        self.events.last_landing_t = t_ev;
                    }
                    Mode::Compliant => {}
                }
                continue;
            }
            self.x.copy_from_slice(&self.x_new);
            rem -= h;
        }
        // terms are evaluated at self.x (after the last trial, event or landing)
        if self.cfg.project && self.mode == Mode::Constrained {
            let tol = self.cfg.projection_tolerance;
            if self.dynm.phi.abs() > tol || self.dynm.phid.abs() > tol {
                self.project()?;
            }
        }
        self.lambda = self.k1_at_x()?;
        if self.mode == Mode::Free {
            self.lambda = 0.0;
        }
        Ok(())
    }

    /// Locate the zero of the event function inside (0, h] by Illinois regula falsi
    /// with re-integration from `self.x`; stores the state just past the event in
    /// `x_best` and returns its time offset. Lift-off: λ(s) = 0 to 1e-9 N;
    /// landing: Φ(s) = 0 to the landing tolerance.
    fn locate_event(&mut self, h: f64, g0: f64, g1: f64) -> Result<f64, SimError> {
        let tol = match self.mode {
            Mode::Free => self.unilateral_tol.unwrap_or(1e-12),
            _ => 1e-9,
        };
        // the trial end state (still in x_new) is the first after-side candidate
        self.x_best.copy_from_slice(&self.x_new);
        crate::roots::illinois(h, g0.max(0.0), g1, tol, |s| {
            let (lam_s, _) = self.trial(s, true)?;
            let gs = self.event_value(lam_s);
            if gs < 0.0 || gs.abs() <= tol {
                self.x_best.copy_from_slice(&self.x_try);
            }
            Ok(gs)
        })
    }

    /// Landing: put q on Φ = 0 (Newton along Jᵀ) and apply the plastic impulse
    /// `q'⁺ = q' − M⁻¹Jᵀ (J q')/(J M⁻¹ Jᵀ)` (the impulse Λ = −Jq'/S ≥ 0 removes the
    /// approach velocity; kinetic energy is lost, the tangential motion kept).
    fn land(&mut self) -> Result<(), SimError> {
        self.project_position()?;
        let s = self.dynm.s;
        let jv = self.dynm.phid;
        let n = self.n;
        self.last_impulse = -jv / s;
        for i in 0..n {
            self.x[n + i] -= self.dynm.minv_jt[i] * jv / s;
        }
        self.dynm.eval(&self.x)?;
        self.mode = Mode::Constrained;
        self.events.landings += 1;
        Ok(())
    }

    /// Newton iterations `q ← q − Jᵀ Φ / (J Jᵀ)` until |Φ| ≤ 1e-15 m (≤ 8); terms
    /// evaluated at the result.
    fn project_position(&mut self) -> Result<(), SimError> {
        let n = self.n;
        for _ in 0..8 {
            if self.dynm.phi.abs() <= 1e-15 {
                return Ok(());
            }
            let jj = dot(&self.dynm.jrow, &self.dynm.jrow);
            if !(jj > 0.0) {
                return Err(SimError::Projection("constraint Jacobian is zero"));
            }
            let c = self.dynm.phi / jj;
            for i in 0..n {
                self.x[i] -= self.dynm.jrow[i] * c;
            }
            self.dynm.eval(&self.x)?;
        }
        if self.dynm.phi.abs() <= 1e-12 {
            Ok(())
        } else {
            Err(SimError::Projection("Newton on Φ did not converge"))
        }
    }

    /// Projection onto the manifold: position by Newton along Jᵀ, then velocity in the
    /// M-metric, `q' ← q' − M⁻¹Jᵀ (J q')/S` (the closest velocity in kinetic energy).
    fn project(&mut self) -> Result<(), SimError> {
        self.project_position()?;
        let n = self.n;
        let c = self.dynm.phid / self.dynm.s;
        for i in 0..n {
            self.x[n + i] -= self.dynm.minv_jt[i] * c;
        }
        self.dynm.eval(&self.x)
    }

    /// Push the current plant state into the sensor history.
    fn record(&mut self) {
        let n = self.n;
        self.rec[..2 * n].copy_from_slice(&self.x);
        let lam = if self.mode == Mode::Free { 0.0 } else { self.lambda };
        let nrm = self.dynm.plane.normal;
        for a in 0..3 {
            self.rec[2 * n + a] = lam * nrm[a];
        }
        let r = self.dynm.data.tool_rotation * self.tool_r_sensor;
        for a in 0..3 {
            for b in 0..3 {
                self.rec[2 * n + 3 + 3 * a + b] = r[(a, b)];
            }
        }
        self.delay.push(self.t, &self.rec);
    }
}
