//! The supervisor's vocabulary: states, faults, inputs, decisions, commands, status.
use arm::MAX_DOF;

use crate::counters::Counters;

/// Why the supervisor latched a fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The newest joint state is older than the watchdog age (or none ever arrived).
    JointStatesStale,
    /// The newest wrench is older than the watchdog age.
    WrenchStale,
    /// Joint `joint` (model index) beyond its URDF position limit minus the margin.
    PositionLimit { joint: u8 },
    /// Joint `joint` faster than velocity_factor × its URDF velocity limit.
    VelocityLimit { joint: u8 },
    /// `law_failures_to_fault` consecutive periods without a usable law torque.
    LawFailure,
    /// The torque command could not be sent (the writer refused or timed out) in every
    /// period for `watchdog.publish_fail_time` (at least two periods): the drive is not
    /// getting what the controller computes.
    CommandPublishFailed,
}

impl Fault {
    pub const fn name(self) -> &'static str {
        match self {
            Fault::JointStatesStale => "joint_states_stale",
            Fault::WrenchStale => "wrench_stale",
            Fault::PositionLimit { .. } => "joint_position_limit",
            Fault::VelocityLimit { .. } => "joint_velocity_limit",
            Fault::LawFailure => "law_failure",
            Fault::CommandPublishFailed => "command_publish_failed",
        }
    }
}

/// Supervisor state.
///
/// | state | torque sent | leaves by |
/// |---|---|---|
/// | `Inactive` | nothing | fresh joint states (and wrench) → `Running` (`auto_arm`) or `Armed` |
/// | `Armed` | Hold at the q of arming | re-arm request with fresh data within limits → `Running` |
/// | `Running` | the law's torque (limited) | stale data / limit / law failure → `Faulted`; contact loss → `ContactLost` |
/// | `ContactLost` | Hold at the q where contact was lost (no force action) | contact back for `regain_time_s` → `Running` (`resume: auto`), or a re-arm request; stale/limit → `Faulted` |
/// | `Faulted(f)` | the reaction of `f` (watchdog: configured; limits, law: Hold) | re-arm request with fresh data within limits → `Running` (never by itself) |
/// | `Stopped` | the shutdown command, once | `restart` (lifecycle activate) → `Inactive`; else never (SIGINT: the process exits) |
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    Inactive,
    Armed,
    Running,
    ContactLost,
    Faulted(Fault),
    Stopped,
}

impl State {
    /// Stable numeric code (for `/hybrid_smc/state`, `/diagnostics`).
    pub const fn code(self) -> u8 {
        match self {
            State::Inactive => 0,
            State::Armed => 1,
            State::Running => 2,
            State::ContactLost => 3,
            State::Faulted(_) => 4,
            State::Stopped => 5,
        }
    }
    pub const fn name(self) -> &'static str {
        match self {
            State::Inactive => "inactive",
            State::Armed => "armed",
            State::Running => "running",
            State::ContactLost => "contact_lost",
            State::Faulted(_) => "faulted",
            State::Stopped => "stopped",
        }
    }
    pub const fn fault(self) -> Option<Fault> {
        match self {
            State::Faulted(f) => Some(f),
            _ => None,
        }
    }
}

/// Where the torque of a [`Command`] came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// Nothing to send (Inactive).
    None,
    /// The control law.
    Law,
    /// The previous torque repeated (one refused law output, or FreezeLastTorque).
    Freeze,
    /// Gravity-compensated joint position hold.
    Hold,
    /// Zero torque.
    Zero,
    /// The final shutdown command.
    Shutdown,
}

/// The newest validated joint sample (model joint order).
#[derive(Debug, Clone, Copy)]
pub struct Joints<'a> {
    pub q: &'a [f64],
    pub v: &'a [f64],
    /// Monotonic arrival time (ns), the same clock as [`Input::now_ns`].
    pub arrival_ns: i64,
}

/// The newest validated wrench, as λ along the plane normal (N, > 0 pressing).
#[derive(Debug, Clone, Copy)]
pub struct Wrench {
    pub lambda: f64,
    pub arrival_ns: i64,
}

/// What the supervisor sees each period.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// Monotonic now (ns).
    pub now_ns: i64,
    /// `None` until a first sample arrived.
    pub joints: Option<Joints<'a>>,
    pub wrench: Option<Wrench>,
}

/// The result of [`Supervisor::begin`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Decision {
    /// Step the control law this period (only in `Running`).
    pub run_law: bool,
    /// First law step after (re)entering `Running`: re-initialise the law (bumpless
    /// start, e.g. `hybrid::Controller::start`) before stepping it.
    pub restart_law: bool,
    pub state: State,
}

/// The torque to send this period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub tau: [f64; MAX_DOF],
    pub n: usize,
    pub publish: bool,
    pub source: Source,
}

impl Command {
    pub fn tau(&self) -> &[f64] {
        &self.tau[..self.n]
    }
}

/// Why the last re-arm request was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RearmRefusal {
    JointStatesStale,
    WrenchStale,
    PositionLimit { joint: u8 },
    VelocityLimit { joint: u8 },
    /// Inactive (no data yet) or Stopped.
    NotArmable,
}

impl RearmRefusal {
    pub const fn name(self) -> &'static str {
        match self {
            RearmRefusal::JointStatesStale => "joint_states_stale",
            RearmRefusal::WrenchStale => "wrench_stale",
            RearmRefusal::PositionLimit { .. } => "joint_position_limit",
            RearmRefusal::VelocityLimit { .. } => "joint_velocity_limit",
            RearmRefusal::NotArmable => "not_armable",
        }
    }
}

/// A `Copy` summary for the reporting thread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Status {
    pub state: State,
    pub counters: Counters,
    pub contact_established: bool,
    pub last_refusal: Option<RearmRefusal>,
    pub q_hold: [f64; MAX_DOF],
    pub n: usize,
    /// Age of the newest joint state / wrench at the last `begin` (ns; i64::MAX = none).
    pub joint_age_ns: i64,
    pub wrench_age_ns: i64,
}

