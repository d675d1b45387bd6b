//! The ROS 2 managed-node lifecycle of the controller (design.ros2.org "Managed nodes",
//! rcl_lifecycle's default state machine), as a pure state machine: which transitions
//! exist from which primary state, by id and by label, with the ids and labels of
//! `lifecycle_msgs/msg/Transition` and `State`. The node serves it on the
//! `lifecycle_msgs` services and the control thread carries each transition out
//! ([`crate::Pipeline::deactivate`], [`crate::Pipeline::activate`],
//! [`crate::Pipeline::cleanup`]).
//!
//! What each primary state means for the controller:
//!
//! | state | torque | leaves by |
//! |---|---|---|
//! | `unconfigured` | nothing published | configure → inactive; shutdown → finalized |
//! | `inactive` | nothing published (the deactivate transition published the `safety.shutdown` command once) | activate → active; cleanup → unconfigured; shutdown → finalized |
//! | `active` | the supervisor's command (its own states: inactive, armed, running, …) | deactivate → inactive; shutdown → finalized |
//! | `finalized` | nothing (the process exits) | – |
//!
//! The transitions are carried out within one control period, so the intermediate
//! states (`configuring`, `activating`, …) appear only in the transition events, as
//! rcl_lifecycle publishes them: one event start → intermediate for the requested
//! transition, one intermediate → goal for its `transition_success`.

/// A primary or intermediate state (`lifecycle_msgs/msg/State`: id, label).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LifecycleState {
    Unconfigured,
    Inactive,
    Active,
    Finalized,
    Configuring,
    CleaningUp,
    ShuttingDown,
    Activating,
    Deactivating,
    ErrorProcessing,
}

impl LifecycleState {
    /// Every state, as `GetAvailableStates` lists them (rcl's order).
    pub const ALL: [LifecycleState; 10] = [
        LifecycleState::Unconfigured,
        LifecycleState::Inactive,
        LifecycleState::Active,
        LifecycleState::Finalized,
        LifecycleState::Configuring,
        LifecycleState::CleaningUp,
        LifecycleState::ShuttingDown,
        LifecycleState::Activating,
        LifecycleState::Deactivating,
        LifecycleState::ErrorProcessing,
    ];

    /// `lifecycle_msgs/msg/State` constant.
    pub const fn id(self) -> u8 {
        match self {
            LifecycleState::Unconfigured => 1,
            LifecycleState::Inactive => 2,
            LifecycleState::Active => 3,
            LifecycleState::Finalized => 4,
            LifecycleState::Configuring => 10,
            LifecycleState::CleaningUp => 11,
            LifecycleState::ShuttingDown => 12,
            LifecycleState::Activating => 13,
            LifecycleState::Deactivating => 14,
            LifecycleState::ErrorProcessing => 15,
        }
    }

    /// rcl_lifecycle's label.
    pub const fn label(self) -> &'static str {
        match self {
            LifecycleState::Unconfigured => "unconfigured",
            LifecycleState::Inactive => "inactive",
            LifecycleState::Active => "active",
            LifecycleState::Finalized => "finalized",
            LifecycleState::Configuring => "configuring",
            LifecycleState::CleaningUp => "cleaningup",
            LifecycleState::ShuttingDown => "shuttingdown",
            LifecycleState::Activating => "activating",
            LifecycleState::Deactivating => "deactivating",
            LifecycleState::ErrorProcessing => "errorprocessing",
        }
    }

    /// The state with `id` (`None`: no such state).
    pub fn from_id(id: u8) -> Option<LifecycleState> {
        LifecycleState::ALL.into_iter().find(|s| s.id() == id)
    }
}

/// A transition a client can request (`lifecycle_msgs/msg/Transition` ids 1..7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    Configure,
    Cleanup,
    Activate,
    Deactivate,
    UnconfiguredShutdown,
    InactiveShutdown,
    ActiveShutdown,
}

impl Transition {
    pub const ALL: [Transition; 7] = [
        Transition::Configure,
        Transition::Cleanup,
        Transition::Activate,
        Transition::Deactivate,
        Transition::UnconfiguredShutdown,
        Transition::InactiveShutdown,
        Transition::ActiveShutdown,
    ];

    /// `lifecycle_msgs/msg/Transition` constant.
    pub const fn id(self) -> u8 {
        match self {
            Transition::Configure => 1,
            Transition::Cleanup => 2,
            Transition::Activate => 3,
            Transition::Deactivate => 4,
            Transition::UnconfiguredShutdown => 5,
            Transition::InactiveShutdown => 6,
            Transition::ActiveShutdown => 7,
        }
    }

    /// rcl_lifecycle's label (the three shutdowns share one).
    pub const fn label(self) -> &'static str {
        match self {
            Transition::Configure => "configure",
            Transition::Cleanup => "cleanup",
            Transition::Activate => "activate",
            Transition::Deactivate => "deactivate",
            Transition::UnconfiguredShutdown | Transition::InactiveShutdown | Transition::ActiveShutdown => "shutdown",
        }
    }

    /// (start, intermediate, goal) primary/intermediate states.
    pub const fn path(self) -> (LifecycleState, LifecycleState, LifecycleState) {
        use LifecycleState as S;
        match self {
            Transition::Configure => (S::Unconfigured, S::Configuring, S::Inactive),
            Transition::Cleanup => (S::Inactive, S::CleaningUp, S::Unconfigured),
            Transition::Activate => (S::Inactive, S::Activating, S::Active),
            Transition::Deactivate => (S::Active, S::Deactivating, S::Inactive),
            Transition::UnconfiguredShutdown => (S::Unconfigured, S::ShuttingDown, S::Finalized),
            Transition::InactiveShutdown => (S::Inactive, S::ShuttingDown, S::Finalized),
            Transition::ActiveShutdown => (S::Active, S::ShuttingDown, S::Finalized),
        }
    }

    /// The id of its `transition_success` (`TRANSITION_ON_<X>_SUCCESS`).
    pub const fn success_id(self) -> u8 {
        match self {
            Transition::Configure => 10,
            Transition::Cleanup => 20,
            Transition::Activate => 30,
            Transition::Deactivate => 40,
            Transition::UnconfiguredShutdown | Transition::InactiveShutdown | Transition::ActiveShutdown => 50,
        }
    }

    /// The transitions available from `state` (`GetAvailableTransitions`).
    pub fn available_from(state: LifecycleState) -> impl Iterator<Item = Transition> {
        Transition::ALL.into_iter().filter(move |t| t.path().0 == state)
    }

    /// The transition a `ChangeState` request names from `state`: by id when it is
    /// non-zero (rcl's rule), else by label. `Err` says why it is refused.
    pub fn requested(state: LifecycleState, id: u8, label: &str) -> Result<Transition, Refused> {
        let found = if id != 0 {
            Transition::available_from(state).find(|t| t.id() == id)
        } else {
            Transition::available_from(state).find(|t| t.label() == label)
        };
        found.ok_or(Refused { state, id })
    }
}

/// A `ChangeState` request naming no transition available from `state`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Refused {
    pub state: LifecycleState,
    pub id: u8,
}

impl std::fmt::Display for Refused {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let avail: Vec<String> = Transition::available_from(self.state).map(|t| format!("{} [{}]", t.label(), t.id())).collect();
        write!(f, "no transition {} from state {}; available: {}", self.id, self.state.label(), avail.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: lifecycle_msgs/msg/State.msg, Transition.msg and rcl_lifecycle's
    /// default_state_machine.c (Jazzy, rcl 9.2.0), copied here by hand: (id, label,
    /// start id, goal id) of each requestable transition.
    const RCL_DEFAULT: [(u8, &str, u8, u8); 7] = [
        (1, "configure", 1, 10),
        (2, "cleanup", 2, 11),
        (3, "activate", 2, 13),
        (4, "deactivate", 3, 14),
        (5, "shutdown", 1, 12),
        (6, "shutdown", 2, 12),
        (7, "shutdown", 3, 12),
    ];

    #[test]
    fn transitions_match_rcl_default_state_machine() {
        for (t, (id, label, start, goal)) in Transition::ALL.iter().zip(RCL_DEFAULT) {
            let (s, mid, _) = t.path();
            assert_eq!((t.id(), t.label(), s.id(), mid.id()), (id, label, start, goal));
        }
    }

    #[test]
    fn state_ids_and_labels_match_lifecycle_msgs() {
        let want = [
            (1, "unconfigured"),
            (2, "inactive"),
            (3, "active"),
            (4, "finalized"),
            (10, "configuring"),
            (11, "cleaningup"),
            (12, "shuttingdown"),
            (13, "activating"),
            (14, "deactivating"),
            (15, "errorprocessing"),
        ];
        for (s, (id, label)) in LifecycleState::ALL.iter().zip(want) {
            assert_eq!((s.id(), s.label()), (id, label));
            assert_eq!(LifecycleState::from_id(id), Some(*s));
        }
        assert_eq!(LifecycleState::from_id(0), None);
    }

    #[test]
    fn available_transitions_per_primary_state() {
        let ids = |s| Transition::available_from(s).map(|t| t.id()).collect::<Vec<_>>();
        assert_eq!(ids(LifecycleState::Unconfigured), vec![1, 5]);
        assert_eq!(ids(LifecycleState::Inactive), vec![2, 3, 6]);
        assert_eq!(ids(LifecycleState::Active), vec![4, 7]);
        assert!(ids(LifecycleState::Finalized).is_empty());
    }

    #[test]
    fn requests_by_id_or_label_and_refusals() {
        use LifecycleState as S;
        assert_eq!(Transition::requested(S::Inactive, 3, ""), Ok(Transition::Activate));
        assert_eq!(Transition::requested(S::Inactive, 0, "activate"), Ok(Transition::Activate));
        assert_eq!(Transition::requested(S::Active, 0, "shutdown"), Ok(Transition::ActiveShutdown));
        assert_eq!(Transition::requested(S::Unconfigured, 0, "shutdown"), Ok(Transition::UnconfiguredShutdown));
        // an id wins over a contradicting label, as in rcl
        assert_eq!(Transition::requested(S::Inactive, 2, "activate"), Ok(Transition::Cleanup));
        let r = Transition::requested(S::Active, 3, "").unwrap_err();
        assert_eq!(r, Refused { state: S::Active, id: 3 });
        assert!(r.to_string().contains("deactivate [4], shutdown [7]"), "{r}");
        assert!(Transition::requested(S::Finalized, 0, "configure").is_err());
        assert!(Transition::requested(S::Unconfigured, 0, "activate").is_err());
    }
}
