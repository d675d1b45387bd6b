//! Simulator configuration (serde-deserialisable; every field has a default).

use serde::{Deserialize, Serialize};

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
