//! The tick's immutable model (Pinocchio style): the nominal arm with the configured
//! gravity and the constants derived once from the configuration — the plane, the
//! partition of q, the sensor mounting, the period, the start target.
use arm::MAX_DOF;
use nalgebra::Matrix3;

use crate::config::Config;
use crate::params::WrenchFrame;

/// Immutable after [`Model::new`]; one per control thread, with one [`arm::Data`]
/// workspace (owned by the [`crate::Pipeline`]).
#[derive(Debug, Clone)]
pub struct Model {
    /// The nominal arm (URDF with `gravity` applied).
    pub arm: arm::Model,
    pub plane: arm::Plane,
    /// Joints n, the q2 (force) joint, the q1 joints in order.
    pub n: usize,
    pub q2: usize,
    pub q1_idx: [usize; MAX_DOF],
    /// `tool_R_sensor` (from `wrench.sensor_rpy`).
    pub tool_r_sensor: Matrix3<f64>,
    pub wrench_frame: WrenchFrame,
    /// Control period T (s).
    pub period_s: f64,
    /// `setpoint.initial_tool` as [x, y, pitch], or hold the start configuration.
    pub initial_tool: Option<[f64; 3]>,
    pub keep_pitch: bool,
    /// `setpoint.force`, `setpoint.ramp_time`, `setpoint.pitch`.
    pub sp_force: f64,
    pub sp_ramp: f64,
    pub sp_pitch: f64,
}

impl Model {
    /// From the URDF model as loaded (joint names as in `cfg`) and the configuration.
    pub fn new(urdf: arm::Model, cfg: &Config) -> Model {
        let p = &cfg.params;
        let arm = urdf.with_gravity(cfg.gravity);
        let n = arm.nv();
        let q2 = cfg.law.q2_index().unwrap_or(n - 1);
        let mut q1_idx = [0; MAX_DOF];
        for (k, j) in (0..n).filter(|&j| j != q2).enumerate() {
            q1_idx[k] = j;
        }
        Model {
            arm,
            plane: cfg.plane,
            n,
            q2,
            q1_idx,
            tool_r_sensor: arm::rpy_matrix([p.sensor_rpy[0], p.sensor_rpy[1], p.sensor_rpy[2]]),
            wrench_frame: p.wrench_frame,
            period_s: 1.0 / p.rate_hz,
            initial_tool: (p.initial_tool.len() == 3).then(|| [p.initial_tool[0], p.initial_tool[1], p.initial_tool[2]]),
            keep_pitch: p.keep_pitch,
            sp_force: p.sp_force,
            sp_ramp: p.sp_ramp,
            sp_pitch: p.sp_pitch,
        }
    }

    /// The q1 part of a full joint vector.
    pub fn q1_of(&self, q: &[f64]) -> [f64; MAX_DOF] {
        let mut q1 = [0.0; MAX_DOF];
        for k in 0..self.n - 1 {
            q1[k] = q[self.q1_idx[k]];
        }
        q1
    }
}
