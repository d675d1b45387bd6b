//! Simulator of a manipulator whose tool is constrained to a plane — the constrained
//! DAE of Bartolini, Ferrara, Punta (2000), §4, eq. (14) (restated in `ALGORITHM.md` §3):
//!
//! ```text
//! M(q) q'' + C(q,q') q' + g(q) = τ + τ_f(q') + Jᵀ(q) λ,     Φ(q) = n·p_tool(q) − d = 0
//! ```
//!
//! **Signs.** The plane's unit normal n points from the surface toward the arm (up, for a
//! table), `J = ∂Φ/∂q = nᵀ J_lin(q)` (a 1×n row, m = 1), and λ is the normal contact force
//! on the tool in newtons: λ > 0 while the tool presses onto the surface (the surface
//! pushes the tool with λ·n). `τ_f` is the plant's joint friction (opposes q').
//!
//! **Index-1 form** (see [`dynamics`]): the constraint is differentiated twice and
//! stabilised (Baumgarte), `J q'' + J' q' = −2αΦ' − β²Φ`, and the saddle-point system
//! `[M Jᵀ; J 0] [q''; −λ] = [τ + τ_f − C q' − g; −J'q' − 2αΦ' − β²Φ]` is solved with a
//! Cholesky factor of M and the scalar Schur complement `J M⁻¹ Jᵀ`, all in
//! preallocated storage. Optional projection of (q, q') back onto Φ = 0, Jq' = 0.
//!
//! **Integrators**: fixed-step RK4 or adaptive Dormand–Prince 5(4) sub-stepping inside
//! each step ([`Integrator`]). The torque is held constant over a step (zero-order hold).
//!
//! **Contact models** ([`ContactModel`]): rigid bilateral (the paper's), rigid
//! unilateral (lift-off when λ would turn negative, landing with a plastic impact, both
//! events located inside the step), compliant (spring–damper on the penetration).
//!
//! **Plant** ([`PlantConfig`]): mass and inertia scaling, tool payload, viscous and
//! (tanh-smoothed) Coulomb friction. **Sensors** ([`SensorConfig`], [`Measurement`]):
//! joint noise, F/T noise and bias, delay, wrench in the sensor frame. Seeded and
//! deterministic: the same configuration and inputs give bit-identical trajectories.
//!
//! `step` and `measure` allocate nothing (see `tests/alloc.rs`).

pub mod config;
pub mod delay;
pub mod dynamics;
mod energy;
pub mod linalg;
pub mod ode;
pub mod rng;
mod roots;
pub mod measurement;
mod sim;
pub mod start;

pub use config::{ContactModel, Integrator, PlantConfig, SensorConfig, SimConfig};
pub use measurement::{ContactEvents, Measurement};
pub use sim::{Simulator, MAX_EVENTS_PER_STEP};
pub use start::holding_torque;

/// Simulator errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The torque vector has the wrong length.
    #[error("torque has {got} components, the model has {expected} joints")]
    TorqueLength {
        /// n.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A torque component is NaN or infinite.
    #[error("torque component {index} is not finite")]
    TorqueNotFinite {
        /// Index of the first bad component.
        index: usize,
    },
    /// An initial state vector has the wrong length.
    #[error("{what} has {got} components, the model has {expected} joints")]
    StateLength {
        /// "q0" or "v0".
        what: &'static str,
        /// n.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An initial state component is NaN or infinite.
    #[error("{what}[{index}] is not finite")]
    StateNotFinite {
        /// "q0" or "v0".
        what: &'static str,
        /// Index.
        index: usize,
    },
    /// Invalid configuration.
    #[error("invalid simulator configuration: {0}")]
    Config(String),
    /// Numerical failure during a step (the state was rolled back).
    #[error("numerical failure: {0}")]
    Numerical(&'static str),
    /// The state could not be projected onto the constraint manifold.
    #[error("projection onto the constraint failed: {0}")]
    Projection(&'static str),
    /// The adaptive integrator's step size underflowed.
    #[error("adaptive step size underflow at t = {t} s")]
    StepSize {
        /// Simulation time.
        t: f64,
    },
    /// `advance` duration negative or not finite.
    #[error("duration must be finite and ≥ 0")]
    BadDuration,
}
