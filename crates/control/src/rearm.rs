//! What the tick decided on a re-arm request (answered by the node's `~/rearm` service).
use safety::{RearmRefusal, State};

/// The outcome of one re-arm request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RearmOutcome {
    /// The supervisor is `running` after the request.
    pub accepted: bool,
    /// It was `running` already (nothing to re-arm).
    pub already_running: bool,
    pub state: State,
    /// Why it was refused (the supervisor's last refusal).
    pub refusal: Option<RearmRefusal>,
}

impl Default for RearmOutcome {
    fn default() -> Self {
        RearmOutcome { accepted: false, already_running: false, state: State::Inactive, refusal: None }
    }
}
