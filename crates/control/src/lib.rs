//! The deployed control tick as a pure crate: measurement in, torque out.
//!
//! [`Pipeline::update`] is the whole period the controller daemon runs — λ from the
//! wrench (forward kinematics and the sensor mounting), the safety supervisor, the
//! hybrid sliding-mode law, the torque limits, the setpoint ramp backstop, the first
//! start and the live gains. The ROS node (`node::controller`) only moves bytes into it
//! and out of it; `hybrid-smc simulate` and the demo run the same code, so every number
//! the README quotes is the deployed tick's.
//!
//! Configuration: [`params::TABLE`] declares every parameter once (type, default,
//! range, length, unit, run-time rule, description); [`Config::from_values`] validates a
//! set of values against it and builds the law's and the supervisor's configurations.
//!
//! Shape: an immutable [`Model`] (the nominal arm and the constants derived from the
//! configuration) and one reusable `arm::Data` per pipeline, as Pinocchio's Model/Data;
//! `update` allocates nothing, never panics, formats and logs nothing — what happened
//! is in its [`Output`] and the [`EventLog`] ([`Pipeline::events`]).
//!
//! No I/O, no threads, no clock of its own: the caller gives the time.
pub mod config;
pub mod convergence;
pub mod events;
pub mod input;
pub mod lifecycle;
pub mod live;
pub mod model;
pub mod params;
pub mod pipeline;
pub mod rearm;

pub use config::Config;
pub use events::{Event, EventLog};
pub use input::{JointSample, SetpointRequest, WrenchSample};
pub use lifecycle::{LifecycleState, Transition};
pub use live::LiveControl;
pub use model::Model;
pub use params::{Params, Trigger, WrenchFrame, NODE_NAME, TABLE};
pub use pipeline::{Input, Output, Pipeline};
pub use rearm::RearmOutcome;

/// Builds the pipeline from resolved `values` and the URDF model as loaded: validation
/// ([`Config::from_values`]), the model, the tick.
pub fn build(values: &::params::Values, urdf: arm::Model) -> Result<(Config, Pipeline), String> {
    let cfg = Config::from_values(values, &urdf).map_err(|e| e.to_string())?;
    let model = Model::new(urdf, &cfg);
    let p = Pipeline::new(model, &cfg)?;
    Ok((cfg, p))
}
