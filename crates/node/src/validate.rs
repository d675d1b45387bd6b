//! Input validation of everything the controller receives. Each check returns a
//! [`Reject`] reason; the node counts it (per reason), logs it at a limited rate and
//! never lets the sample reach the control step.
use std::sync::atomic::{AtomicU64, Ordering};

use crate::msgs::{JointState, MAX_JOINTS};

/// Why an input was rejected.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(usize)]
pub enum Reject {
    JointNonFinite,
    JointLength,
    JointUnknownName,
    JointMissingName,
    JointDuplicateName,
    JointTimeBackwards,
    WrenchNonFinite,
    WrenchFrame,
    WrenchTimeBackwards,
    SetpointNonFinite,
    SetpointOutOfLimits,
    SetpointLength,
    StepError,
    SetpointRate,
    JointUndecodable,
    JointEncoding,
    WrenchUndecodable,
    WrenchEncoding,
    SetpointUndecodable,
    SetpointEncoding,
}

impl Reject {
    pub const COUNT: usize = 20;
    pub const ALL: [Reject; Reject::COUNT] = [
        Reject::JointNonFinite,
        Reject::JointLength,
        Reject::JointUnknownName,
        Reject::JointMissingName,
        Reject::JointDuplicateName,
        Reject::JointTimeBackwards,
        Reject::WrenchNonFinite,
        Reject::WrenchFrame,
        Reject::WrenchTimeBackwards,
        Reject::SetpointNonFinite,
        Reject::SetpointOutOfLimits,
        Reject::SetpointLength,
        Reject::StepError,
        Reject::SetpointRate,
        Reject::JointUndecodable,
        Reject::JointEncoding,
        Reject::WrenchUndecodable,
        Reject::WrenchEncoding,
        Reject::SetpointUndecodable,
        Reject::SetpointEncoding,
    ];
    pub fn name(self) -> &'static str {
        match self {
            Reject::JointNonFinite => "joint_states_non_finite",
            Reject::JointLength => "joint_states_bad_length",
            Reject::JointUnknownName => "joint_states_unknown_name",
            Reject::JointMissingName => "joint_states_missing_name",
            Reject::JointDuplicateName => "joint_states_duplicate_name",
            Reject::JointTimeBackwards => "joint_states_time_backwards",
            Reject::WrenchNonFinite => "wrench_non_finite",
            Reject::WrenchFrame => "wrench_unknown_frame",
            Reject::WrenchTimeBackwards => "wrench_time_backwards",
            Reject::SetpointNonFinite => "setpoint_non_finite",
            Reject::SetpointOutOfLimits => "setpoint_out_of_limits",
            Reject::SetpointLength => "setpoint_bad_length",
            Reject::StepError => "controller_step_refused",
            Reject::SetpointRate => "setpoint_too_fast",
            Reject::JointUndecodable => "joint_states_undecodable",
            Reject::JointEncoding => "joint_states_unsupported_encoding",
            Reject::WrenchUndecodable => "wrench_undecodable",
            Reject::WrenchEncoding => "wrench_unsupported_encoding",
            Reject::SetpointUndecodable => "setpoint_undecodable",
            Reject::SetpointEncoding => "setpoint_unsupported_encoding",
        }
    }
}

/// Per-reason counters plus a rate-limited logger.
pub struct Counters {
    counts: [AtomicU64; Reject::COUNT],
}

impl Default for Counters {
    fn default() -> Self {
        Counters { counts: std::array::from_fn(|_| AtomicU64::new(0)) }
    }
}

impl Counters {
    /// Counts one rejection; logs the 1st, 10th, 100th, ... of each reason.
    pub fn reject(&self, r: Reject, detail: &dyn std::fmt::Display) {
        let n = self.counts[r as usize].fetch_add(1, Ordering::Relaxed) + 1;
        if n.is_power_of_two() || n % 1000 == 0 {
            tracing::warn!(reason = r.name(), count = n, "input rejected: {detail}");
        }
    }
    /// Counts without logging (hot path).
    #[inline]
    pub fn count(&self, r: Reject) {
        self.counts[r as usize].fetch_add(1, Ordering::Relaxed);
    }
    pub fn get(&self, r: Reject) -> u64 {
        self.counts[r as usize].load(Ordering::Relaxed)
    }
    pub fn total(&self) -> u64 {
        self.counts.iter().map(|c| c.load(Ordering::Relaxed)).sum()
    }
}

pub use control::JointSample;

/// Which input a sample the reader could not decode came in on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    Joint,
    Wrench,
    /// Any setpoint topic and `hybrid_smc/rearm`.
    Setpoint,
}

/// The reason for a sample the reader took but could not hand out: an encapsulation
/// this node does not decode (RustDDS decodes CDR and PL_CDR, little- and big-endian;
/// XCDR2 `CDR2_*` / `D_CDR2_*` is refused with "Unknown representation id"), or bytes
/// that do not decode as the message type.
pub fn read_error(s: Stream, e: &ros2_client::error::ReadError) -> Reject {
    let encoding = matches!(e, ros2_client::error::ReadError::Deserialization { reason } if reason.contains("Unknown representation id"));
    match (s, encoding) {
        (Stream::Joint, true) => Reject::JointEncoding,
        (Stream::Joint, false) => Reject::JointUndecodable,
        (Stream::Wrench, true) => Reject::WrenchEncoding,
        (Stream::Wrench, false) => Reject::WrenchUndecodable,
        (Stream::Setpoint, true) => Reject::SetpointEncoding,
        (Stream::Setpoint, false) => Reject::SetpointUndecodable,
    }
}

/// Maps a `JointState` onto the model joint order **by name**.
///
/// Rules: `position` and `velocity` must have one entry per name (`effort` may be empty
/// or full); every model joint must appear exactly once; extra names that are not model
/// joints are an error (a misconfigured robot, not something to ignore); all values
/// finite; the stamp must not go backwards relative to `last_stamp`.
pub fn joint_state(msg: &JointState, model_names: &[String], last_stamp: f64) -> Result<JointSample, (Reject, String)> {
    let n = model_names.len();
    let k = msg.name.len();
    if msg.position.len() != k || msg.velocity.len() != k || !(msg.effort.is_empty() || msg.effort.len() == k) {
        return Err((
            Reject::JointLength,
            format!("{} names, {} positions, {} velocities, {} efforts", k, msg.position.len(), msg.velocity.len(), msg.effort.len()),
        ));
    }
    if n > MAX_JOINTS {
        return Err((Reject::JointLength, format!("model has {n} joints > {MAX_JOINTS}")));
    }
    let mut s = JointSample { n, has_effort: !msg.effort.is_empty(), ..Default::default() };
    let mut seen = [false; MAX_JOINTS];
    for (i, name) in msg.name.iter().enumerate() {
        let Some(j) = model_names.iter().position(|m| m == name) else {
            return Err((Reject::JointUnknownName, format!("unknown joint '{name}'")));
        };
        if seen[j] {
            return Err((Reject::JointDuplicateName, format!("joint '{name}' appears twice")));
        }
        seen[j] = true;
        let (p, v) = (msg.position[i], msg.velocity[i]);
        let e = if s.has_effort { msg.effort[i] } else { 0.0 };
        if !(p.is_finite() && v.is_finite() && e.is_finite()) {
            return Err((Reject::JointNonFinite, format!("joint '{name}': position {p}, velocity {v}, effort {e}")));
        }
        s.q[j] = p;
        s.v[j] = v;
        s.effort[j] = e;
    }
    if let Some(j) = (0..n).find(|&j| !seen[j]) {
        return Err((Reject::JointMissingName, format!("joint '{}' missing", model_names[j])));
    }
    let t = msg.header.stamp.as_secs();
    if t < last_stamp {
        return Err((Reject::JointTimeBackwards, format!("stamp {t} < previous {last_stamp}")));
    }
    s.stamp = t;
    Ok(s)
}

/// All finite.
pub fn finite(xs: &[f64]) -> bool {
    xs.iter().all(|x| x.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Header, Time};

    fn names() -> Vec<String> {
        ["a", "b", "c"].iter().map(|s| s.to_string()).collect()
    }
    fn js(n: &[&str], p: &[f64]) -> JointState {
        JointState {
            header: Header { stamp: Time { sec: 1, nanosec: 0 }, frame_id: String::new() },
            name: n.iter().map(|s| s.to_string()).collect(),
            position: p.to_vec(),
            velocity: vec![0.0; p.len()],
            effort: vec![],
        }
    }

    #[test]
    fn matched_by_name_not_position() {
        let s = joint_state(&js(&["c", "a", "b"], &[3.0, 1.0, 2.0]), &names(), 0.0).unwrap();
        assert_eq!(&s.q[..3], &[1.0, 2.0, 3.0]);
    }

    #[test]
    fn each_bad_input_has_its_reason() {
        let m = names();
        let r = |msg: JointState| joint_state(&msg, &m, 0.0).unwrap_err().0;
        assert_eq!(r(js(&["a", "b", "x"], &[0.0; 3])), Reject::JointUnknownName);
        assert_eq!(r(js(&["a", "b"], &[0.0; 2])), Reject::JointMissingName);
        assert_eq!(r(js(&["a", "a", "b", "c"], &[0.0; 4])), Reject::JointDuplicateName);
        assert_eq!(r(js(&["a", "b", "c"], &[0.0, f64::NAN, 0.0])), Reject::JointNonFinite);
        assert_eq!(r(js(&["a", "b", "c"], &[0.0, f64::INFINITY, 0.0])), Reject::JointNonFinite);
        let mut bad = js(&["a", "b", "c"], &[0.0; 3]);
        bad.velocity.pop();
        assert_eq!(r(bad), Reject::JointLength);
        let ok = js(&["a", "b", "c"], &[0.0; 3]);
        assert_eq!(joint_state(&ok, &m, 5.0).unwrap_err().0, Reject::JointTimeBackwards);
    }
}
