//! Simulator configuration (serde-deserialisable; every field has a default).

use serde::{Deserialize, Serialize};

use crate::SimError;

/// How the tool interacts with the plane Φ(q) = n·p_tool − d (see `arm::constraint`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ContactModel {
    /// Rigid bilateral constraint Φ = 0 for all time (the paper's eq. 14): λ may take
    /// either sign (λ < 0 means the plane pulls the tool).
    Bilateral,
    /// Rigid unilateral contact: while in contact as [`ContactModel::Bilateral`]; the tool
    /// lifts off at the instant λ would become negative (free flight, λ = 0) and lands
    /// again when Φ reaches 0 while approaching, with a plastic impact (the normal
    /// velocity is removed by an impulse along Jᵀ in the M-metric). Both events are
    /// located inside the step; the landing instant to `|Φ| ≤ landing_tolerance_m`.
    Unilateral {
        /// Tolerance (m) on Φ when locating the landing instant (also: at reset, a tool
        /// closer than this to the plane starts in contact).
        landing_tolerance_m: f64,
    },
    /// Compliant (penalty) contact: `λ = max(0, −k Φ − c Φ')` while Φ < 0 (penetration),
    /// 0 above the plane. `stiffness` k in N/m, `damping` c in N·s/m.
    Compliant {
        /// k (N/m).
        stiffness: f64,
        /// c (N·s/m).
        damping: f64,
    },
}

impl Default for ContactModel {
    fn default() -> Self {
        ContactModel::Bilateral
    }
}

/// Time integrator for one control period `dt` (torque held constant).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Integrator {
    /// One classical RK4 step per `dt`.
    Rk4,
    /// Adaptive Dormand–Prince 5(4): sub-steps inside each `dt` with error control
    /// `‖e_i / (atol + rtol·|x_i|)‖_rms ≤ 1` on the state x = [q; q'].
    Rk45 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (rad, rad/s).
        atol: f64,
    },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Rk4
    }
}

/// How the simulated plant differs from the nominal model passed to
/// [`crate::Simulator::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantConfig {
    /// Every moving body's mass × `mass_scale`.
    pub mass_scale: f64,
    /// Every moving body's rotational inertia about its COM × `inertia_scale`.
    pub inertia_scale: f64,
    /// Payload rigidly attached to the tool frame (kg); 0 = none.
    pub payload_mass: f64,
    /// Payload COM in tool-frame coordinates (m).
    pub payload_com: [f64; 3],
    /// Payload rotational inertia about its COM, tool-frame axes:
    /// `[ixx, iyy, izz, ixy, ixz, iyz]` (kg·m²); zeros = point mass.
    pub payload_inertia: [f64; 6],
    /// Viscous joint friction `b_i` (N·m·s/rad): τ_f,i = −b_i q'_i. Empty: the URDF
    /// `<dynamics damping>` values; one value: the same for every joint.
    pub viscous: Vec<f64>,
    /// Coulomb joint friction `c_i` (N·m), smoothed: τ_f,i = −c_i tanh(q'_i / ε). Empty:
    /// the URDF `<dynamics friction>` values; one value: the same for every joint.
    pub coulomb: Vec<f64>,
    /// ε (rad/s) of the tanh smoothing of Coulomb friction. The smoothing keeps the ODE
    /// smooth (needed by RK4/RK45) at the price of a viscous slope c/ε around q' = 0;
    /// for explicit RK4 keep `dt · c / (ε · m_min) < 2.5` (m_min: smallest joint inertia)
    /// or the friction term itself becomes unstable.
    pub coulomb_smoothing: f64,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            mass_scale: 1.0,
            inertia_scale: 1.0,
            payload_mass: 0.0,
            payload_com: [0.0; 3],
            payload_inertia: [0.0; 6],
            viscous: Vec::new(),
            coulomb: Vec::new(),
            coulomb_smoothing: 0.05,
        }
    }
}

/// Sensor imperfections. Noise is zero-mean Gaussian, independent per component and
/// per call to [`crate::Simulator::measure`], from the simulator's seeded generator.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorConfig {
    /// Joint position noise std (rad).
    pub q_noise_std: f64,
    /// Joint velocity noise std (rad/s).
    pub v_noise_std: f64,
    /// Force noise std per axis (N).
    pub force_noise_std: f64,
    /// Torque noise std per axis (N·m).
    pub torque_noise_std: f64,
    /// Constant force bias, sensor frame (N).
    pub force_bias: [f64; 3],
    /// Measurement delay (s): a reading returns the plant state of the newest simulation
    /// step at or before `t − delay_s` (stamped with that time).
    pub delay_s: f64,
    /// Orientation of the F/T sensor frame relative to the tool frame, URDF roll-pitch-yaw
    /// (rad): `tool_R_sensor = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub sensor_frame_rotation_rpy: [f64; 3],
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            q_noise_std: 0.0,
            v_noise_std: 0.0,
            force_noise_std: 0.0,
            torque_noise_std: 0.0,
            force_bias: [0.0; 3],
            delay_s: 0.0,
            sensor_frame_rotation_rpy: [0.0; 3],
        }
    }
}

/// Simulator configuration. Default: rigid bilateral plane, RK4, dt = 0.1 ms,
/// Baumgarte α = β = 20 s⁻¹, projection on, nominal plant, ideal sensors, seed 0.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Step (s): the zero-order-hold period of [`crate::Simulator::step`].
    pub dt: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Contact model.
    pub contact: ContactModel,
    /// Baumgarte damping α (1/s): the rigid constraint is imposed at acceleration level
    /// as Φ'' + 2αΦ' + β²Φ = 0.
    pub baumgarte_alpha: f64,
    /// Baumgarte stiffness β (1/s).
    pub baumgarte_beta: f64,
    /// After each step in rigid contact, project q and q' back onto Φ = 0, Jq' = 0 when
    /// a residual exceeds `projection_tolerance`.
    pub project: bool,
    /// Residual (m, m/s) above which the projection runs; 0 = after every step.
    pub projection_tolerance: f64,
    /// Joint adjusted by [`crate::Simulator::reset`] to put the initial state on the
    /// manifold (model index). `None`: the joint with the largest |∂Φ/∂q_i| at q0.
    pub reset_joint: Option<usize>,
    /// Plant deviations from the nominal model.
    pub plant: PlantConfig,
    /// Sensor model.
    pub sensors: SensorConfig,
    /// Seed of the sensor-noise generator.
    pub seed: u64,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            dt: 1e-4,
            integrator: Integrator::Rk4,
            contact: ContactModel::Bilateral,
            baumgarte_alpha: 20.0,
            baumgarte_beta: 20.0,
            project: true,
            projection_tolerance: 1e-12,
            reset_joint: None,
            plant: PlantConfig::default(),
            sensors: SensorConfig::default(),
            seed: 0,
        }
    }
}

fn check_nonneg(what: &str, x: f64) -> Result<(), SimError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(SimError::Config(format!("{what} must be finite and ≥ 0 (got {x})")))
    }
}

impl SimConfig {
    /// Can a simulator of `n` joints on `plane` run with this configuration? Every
    /// number finite and in its domain (dt > 0, tolerances ≥ 0, scales > 0, …), the
    /// plane's normal unit, `reset_joint` a joint.
    pub fn validate(&self, n: usize, plane: &arm::Plane) -> Result<(), SimError> {
        let cfg = self;
        if !(cfg.dt.is_finite() && cfg.dt > 0.0) {
            return Err(SimError::Config(format!("dt must be finite and > 0 (got {})", cfg.dt)));
        }
        if let Integrator::Rk45 { rtol, atol } = cfg.integrator {
            if !(rtol.is_finite() && atol.is_finite() && rtol >= 0.0 && atol >= 0.0 && rtol + atol > 0.0) {
                return Err(SimError::Config("rk45 tolerances must be finite, ≥ 0, not both 0".into()));
            }
        }
        check_nonneg("baumgarte_alpha", cfg.baumgarte_alpha)?;
        check_nonneg("baumgarte_beta", cfg.baumgarte_beta)?;
        check_nonneg("projection_tolerance", cfg.projection_tolerance)?;
        match cfg.contact {
            ContactModel::Bilateral => {}
            ContactModel::Unilateral { landing_tolerance_m } => {
                if !(landing_tolerance_m.is_finite() && landing_tolerance_m > 0.0) {
                    return Err(SimError::Config("landing_tolerance_m must be finite and > 0".into()));
                }
            }
            ContactModel::Compliant { stiffness, damping } => {
                check_nonneg("contact stiffness", stiffness)?;
                check_nonneg("contact damping", damping)?;
            }
        }
        let p = &cfg.plant;
        for (w, x) in [("plant.mass_scale", p.mass_scale), ("plant.inertia_scale", p.inertia_scale)] {
            if !(x.is_finite() && x > 0.0) {
                return Err(SimError::Config(format!("{w} must be finite and > 0 (got {x})")));
            }
        }
        check_nonneg("plant.payload_mass", p.payload_mass)?;
        if !(p.coulomb_smoothing.is_finite() && p.coulomb_smoothing > 0.0) {
            return Err(SimError::Config("plant.coulomb_smoothing must be finite and > 0".into()));
        }
        if !p.payload_com.iter().chain(p.payload_inertia.iter()).all(|x| x.is_finite()) {
            return Err(SimError::Config("plant payload values must be finite".into()));
        }
        let s = &cfg.sensors;
        for (w, x) in [
            ("sensors.q_noise_std", s.q_noise_std),
            ("sensors.v_noise_std", s.v_noise_std),
            ("sensors.force_noise_std", s.force_noise_std),
            ("sensors.torque_noise_std", s.torque_noise_std),
            ("sensors.delay_s", s.delay_s),
        ] {
            check_nonneg(w, x)?;
        }
        if !s.force_bias.iter().chain(s.sensor_frame_rotation_rpy.iter()).all(|x| x.is_finite()) {
            return Err(SimError::Config("sensor bias / frame rotation must be finite".into()));
        }
        let nrm = plane.normal.norm();
        if !((nrm - 1.0).abs() < 1e-9 && plane.offset.is_finite()) {
            return Err(SimError::Config(format!("plane normal must be unit (|n| = {nrm}) and offset finite")));
        }
        if let Some(j) = cfg.reset_joint {
            if j >= n {
                return Err(SimError::Config(format!("reset_joint {j} out of range (n = {n})")));
            }
        }
        Ok(())
    }
}

/// A per-joint plant vector: empty = the URDF values (`urdf(i)`), one value = the same for
/// every joint, else one per joint; finite and ≥ 0.
pub(crate) fn per_joint(name: &str, v: &[f64], urdf: impl Fn(usize) -> f64, n: usize) -> Result<Vec<f64>, SimError> {
    let out: Vec<f64> = match v.len() {
        0 => (0..n).map(urdf).collect(),
        1 => vec![v[0]; n],
        l if l == n => v.to_vec(),
        l => {
            return Err(SimError::Config(format!("plant.{name} has {l} values, the model has {n} joints")));
        }
    };
    if out.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
        return Err(SimError::Config(format!("plant.{name} must be finite and ≥ 0")));
    }
    Ok(out)
}


impl PlantConfig {
    /// The plant from the nominal `model`: masses and inertias scaled, the tool payload
    /// attached, and the viscous and Coulomb friction per joint (see [`per_joint`]).
    pub(crate) fn build(&self, model: &arm::Model) -> Result<(arm::Model, Vec<f64>, Vec<f64>), SimError> {
        let n = model.nv();
        let mut plant = model.with_mass_scale(self.mass_scale, self.inertia_scale);
        let pi = self.payload_inertia;
        if self.payload_mass > 0.0 || pi.iter().any(|&x| x != 0.0) {
            let inertia = nalgebra::Matrix3::new(pi[0], pi[3], pi[4], pi[3], pi[1], pi[5], pi[4], pi[5], pi[2]);
            plant = plant.with_tool_payload(self.payload_mass, nalgebra::Vector3::from(self.payload_com), inertia);
        }
        let dynj = model.joint_dynamics();
        let viscous = per_joint("viscous", &self.viscous, |i| dynj.get(i).map_or(0.0, |d| d.damping), n)?;
        let coulomb = per_joint("coulomb", &self.coulomb, |i| dynj.get(i).map_or(0.0, |d| d.friction), n)?;
        Ok((plant, viscous, coulomb))
    }
}
