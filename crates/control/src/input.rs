//! What the tick reads: the newest validated samples (fixed size, `Copy`) and the
//! setpoint requests that change its reference.
use arm::MAX_DOF;
use hybrid::{Setpoint, Target};

/// A validated joint sample in model order.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointSample {
    /// Time stamp (s): the step time t of the law (monotonic).
    pub stamp: f64,
    /// Arrival on the tick's monotonic clock (ns): ages and the watchdog.
    pub arrival_ns: i64,
    pub n: usize,
    pub q: [f64; MAX_DOF],
    pub v: [f64; MAX_DOF],
    /// Applied joint torques (N·m), when the source gives them (`start: measured_effort`).
    pub effort: [f64; MAX_DOF],
    pub has_effort: bool,
}

impl JointSample {
    /// From slices of n values (n ≤ MAX_DOF; longer slices are cut).
    pub fn from_slices(stamp: f64, arrival_ns: i64, q: &[f64], v: &[f64], effort: Option<&[f64]>) -> JointSample {
        let n = q.len().min(v.len()).min(MAX_DOF);
        let mut s = JointSample { stamp, arrival_ns, n, has_effort: effort.is_some(), ..Default::default() };
        s.q[..n].copy_from_slice(&q[..n]);
        s.v[..n].copy_from_slice(&v[..n]);
        if let Some(e) = effort {
            let k = e.len().min(n);
            s.effort[..k].copy_from_slice(&e[..k]);
        }
        s
    }
}

/// A validated wrench sample: the force the environment applies to the tool, in the
/// frame `wrench.frame` says (the F/T sensor's, by default).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct WrenchSample {
    pub stamp: f64,
    /// Arrival (ns, the tick's clock); 0 = none yet.
    pub arrival_ns: i64,
    pub force: [f64; 3],
}

/// A change of the reference, merged by the tick into its current setpoint (so a
/// force-only change keeps the position target, and the other way round). The only
/// writer of the tick's setpoint is the tick itself. `Copy` and fixed size (it crosses a
/// bounded queue without allocating), hence the large `Full` variant.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)]
pub enum SetpointRequest {
    /// λd (N) over `ramp_time` (s); the target stays.
    Force { lambda_d: f64, ramp_time: f64 },
    /// A tool point (x, y) on the plane (m) at the pitch position setpoints use
    /// (`setpoint.pitch`, or the start pitch with `setpoint.keep_pitch`); λd stays.
    Tool { x: f64, y: f64, ramp_time: f64 },
    /// q1d (n − 1 values, the order of q without q2); λd stays.
    Joint { q1d: [f64; MAX_DOF], ramp_time: f64 },
    /// Force and tool point together.
    Hybrid { lambda_d: f64, x: f64, y: f64, ramp_time: f64 },
    /// A whole setpoint (any target: circle, polyline, …).
    Full(Setpoint),
}

impl SetpointRequest {
    /// `cur` with this change; `pitch`: the pitch of position setpoints.
    pub fn merged(&self, cur: &Setpoint, pitch: f64) -> Setpoint {
        match *self {
            SetpointRequest::Force { lambda_d, ramp_time } => Setpoint { lambda_d, ramp_time, ..*cur },
            SetpointRequest::Tool { x, y, ramp_time } => Setpoint { target: Target::Tool { x, y, pitch }, ramp_time, ..*cur },
            SetpointRequest::Joint { q1d, ramp_time } => Setpoint { target: Target::Joint { q1d }, ramp_time, ..*cur },
            SetpointRequest::Hybrid { lambda_d, x, y, ramp_time } => Setpoint { lambda_d, target: Target::Tool { x, y, pitch }, ramp_time },
            SetpointRequest::Full(sp) => sp,
        }
    }

    /// Does it set the position target?
    pub fn sets_target(&self) -> bool {
        !matches!(self, SetpointRequest::Force { .. })
    }
}
