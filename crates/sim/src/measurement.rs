//! What the simulator reports besides its state: a sensor reading and the contact
//! events.

/// One sensor reading, as a controller would receive it.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurement {
    /// Time stamp of the sample (s): the simulation time the plant was in this state
    /// (earlier than [`Simulator::time`] by the configured delay).
    pub t: f64,
    /// Joint positions (rad), with noise.
    pub q: Vec<f64>,
    /// Joint velocities (rad/s), with noise.
    pub v: Vec<f64>,
    /// Force (N) on the F/T sensor, sensor frame — the contact force the environment
    /// applies to the tool, `sensor_R_world · λ n`, plus bias and noise (what a
    /// `geometry_msgs/WrenchStamped` in the sensor frame carries). With the sensor axes
    /// aligned with the world and a horizontal table, pressing reads `force[2] = +λ`.
    pub force: [f64; 3],
    /// Torque (N·m) about the sensor origin, sensor frame (the contact is at the tool
    /// origin, which is the sensor origin: noise only).
    pub torque: [f64; 3],
    /// `world_R_sensor` at the sample time (row-major), so that `R · force` is the force
    /// in world axes.
    pub frame_rotation: [[f64; 3]; 3],
}

impl Measurement {
    /// Preallocated reading for `n` joints.
    pub fn new(n: usize) -> Measurement {
        Measurement {
            t: 0.0,
            q: vec![0.0; n],
            v: vec![0.0; n],
            force: [0.0; 3],
            torque: [0.0; 3],
            frame_rotation: [[0.0; 3]; 3],
        }
    }
}

/// Counters of contact events since the last reset.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactEvents {
    /// Lift-offs (unilateral: λ reached 0 and the tool left the plane).
    pub lift_offs: u64,
    /// Landings (unilateral: plastic impacts).
    pub landings: u64,
    /// Located time of the last lift-off (s), NaN if none.
    pub last_lift_off_t: f64,
    /// Located time of the last landing (s), NaN if none.
    pub last_landing_t: f64,
}

impl ContactEvents {
    pub(crate) fn cleared() -> Self {
        ContactEvents { lift_offs: 0, landings: 0, last_lift_off_t: f64::NAN, last_landing_t: f64::NAN }
    }
}
