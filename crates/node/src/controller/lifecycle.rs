//! The controller's ROS 2 lifecycle interface, as rclcpp_lifecycle serves it: the
//! `lifecycle_msgs` services `~/change_state`, `~/get_state`, `~/get_available_states`,
//! `~/get_available_transitions`, `~/get_transition_graph` (both request layouts,
//! [`DualServer`]) and the `~/transition_event` topic, so `ros2 lifecycle
//! nodes/get/list/set` work. The state machine is `control::lifecycle`; the control
//! thread owns the state and carries out each transition within one period
//! (`controller::tick`), so a request is answered with the actual outcome.
//!
//! Hand-over ([`LifecycleLink`]): the service thread stores the requested transition id
//! in an atomic; the control thread takes it, performs it, publishes the new state id
//! and queues a [`Record`] (bounded, never blocking the control thread); this thread
//! publishes the two transition events of each record (start → intermediate for the
//! transition, intermediate → goal for its `transition_success`, as rcl_lifecycle does)
//! and answers the waiting request.
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::{Duration, Instant};

use control::lifecycle::{LifecycleState, Transition};
use ros2_client::{Context, Node, Publisher, ServiceTypeName};
use rustdds::mio1::{Events, Poll, Token};
use serde::{Deserialize, Serialize};

use super::snapshot::Stats;
use crate::dual_service::DualServer;

/// `lifecycle_msgs/msg/State`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StateMsg {
    pub id: u8,
    pub label: String,
}
/// `lifecycle_msgs/msg/Transition`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TransitionMsg {
    pub id: u8,
    pub label: String,
}
/// `lifecycle_msgs/msg/TransitionDescription`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TransitionDescription {
    pub transition: TransitionMsg,
    pub start_state: StateMsg,
    pub goal_state: StateMsg,
}
/// `lifecycle_msgs/msg/TransitionEvent`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// Nanoseconds since the Unix epoch.
    pub timestamp: u64,
    pub transition: TransitionMsg,
    pub start_state: StateMsg,
    pub goal_state: StateMsg,
}
/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    pub transition: TransitionMsg,
}
/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    pub success: bool,
}
/// The request of `GetState`, `GetAvailableStates`, `GetAvailableTransitions`,
/// `GetTransitionGraph` (no fields: CDR's one placeholder byte).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EmptyRequest {
    pub structure_needs_at_least_one_member: u8,
}
/// `lifecycle_msgs/srv/GetState` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GetStateResponse {
    pub current_state: StateMsg,
}
/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    pub available_states: Vec<StateMsg>,
}
/// `lifecycle_msgs/srv/GetAvailableTransitions` and `GetTransitionGraph` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TransitionsResponse {
    pub available_transitions: Vec<TransitionDescription>,
}

macro_rules! impl_message {
    ($($t:ty),*) => { $(impl ros2_client::Message for $t {})* };
}
impl_message!(
    StateMsg, TransitionMsg, TransitionDescription, TransitionEvent, ChangeStateRequest, ChangeStateResponse, EmptyRequest,
    GetStateResponse, GetAvailableStatesResponse, TransitionsResponse
);

fn state_msg(s: LifecycleState) -> StateMsg {
    StateMsg { id: s.id(), label: s.label().into() }
}

fn describe(t: Transition) -> TransitionDescription {
    let (start, mid, _) = t.path();
    TransitionDescription { transition: TransitionMsg { id: t.id(), label: t.label().into() }, start_state: state_msg(start), goal_state: state_msg(mid) }
}

/// The transition graph (`GetTransitionGraph`): each requestable transition (primary →
/// intermediate) and each `transition_success` (intermediate → goal). The failure and
/// error transitions of rcl's graph are left out: this node's transitions cannot fail
/// half-way.
pub fn transition_graph() -> Vec<TransitionDescription> {
    let mut g: Vec<TransitionDescription> = Transition::ALL.iter().map(|t| describe(*t)).collect();
    for t in Transition::ALL {
        let (_, mid, goal) = t.path();
        if g.iter().any(|d| d.transition.id == t.success_id() && d.start_state.id == mid.id()) {
            continue; // the three shutdowns share shuttingdown → finalized
        }
        g.push(TransitionDescription {
            transition: TransitionMsg { id: t.success_id(), label: "transition_success".into() },
            start_state: state_msg(mid),
            goal_state: state_msg(goal),
        });
    }
    g
}

/// The two events of one transition carried out (rcl_lifecycle's pair).
pub fn events_of(t: Transition, timestamp: u64) -> [TransitionEvent; 2] {
    let (start, mid, goal) = t.path();
    [
        TransitionEvent { timestamp, transition: TransitionMsg { id: t.id(), label: t.label().into() }, start_state: state_msg(start), goal_state: state_msg(mid) },
        TransitionEvent {
            timestamp,
            transition: TransitionMsg { id: t.success_id(), label: "transition_success".into() },
            start_state: state_msg(mid),
            goal_state: state_msg(goal),
        },
    ]
}

/// What the control thread did with a request (or by itself at start).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Record {
    Done(Transition),
    /// The id named no transition available in the control thread's state.
    Refused(u8),
}

/// Shared by the service thread and the control thread.
#[derive(Debug)]
pub struct LifecycleLink {
    /// The current primary state's id (written by the control thread only).
    pub current: AtomicU8,
    /// A requested transition id, 0 = none (written by the service thread, taken by the
    /// control thread).
    pub request: AtomicU8,
}

impl Default for LifecycleLink {
    fn default() -> Self {
        LifecycleLink { current: AtomicU8::new(LifecycleState::Unconfigured.id()), request: AtomicU8::new(0) }
    }
}

impl LifecycleLink {
    pub fn state(&self) -> LifecycleState {
        LifecycleState::from_id(self.current.load(Ordering::Acquire)).unwrap_or(LifecycleState::Unconfigured)
    }
}

/// The five servers and the event writer of the controller node.
pub struct LifecycleServices {
    change: DualServer<ChangeStateRequest, ChangeStateResponse>,
    get: DualServer<EmptyRequest, GetStateResponse>,
    states: DualServer<EmptyRequest, GetAvailableStatesResponse>,
    transitions: DualServer<EmptyRequest, TransitionsResponse>,
    graph: DualServer<EmptyRequest, TransitionsResponse>,
    events: Publisher<TransitionEvent>,
    stats: Arc<Stats>,
}

/// Longest wait for the control thread to carry a transition out.
pub const ANSWER_WITHIN: Duration = Duration::from_secs(2);

impl LifecycleServices {
    /// Creates the servers `<fqn>/change_state` … and the `<fqn>/transition_event` writer
    /// (reliable, volatile, keep-last 10: rcl_lifecycle's default QoS).
    pub fn new(ctx: &Context, node: &mut Node, fqn: &str, stats: Arc<Stats>) -> Result<Self, String> {
        let svc = |n: &str| format!("{}/{n}", fqn.trim_end_matches('/'));
        let ty = |t: &str| ServiceTypeName::new("lifecycle_msgs", t);
        let q = crate::qos::RELIABLE10;
        let ev_topic = svc("transition_event");
        let tp = crate::dds::topic(node, &ev_topic, "lifecycle_msgs", "TransitionEvent", &q)?;
        let events = node.create_publisher::<TransitionEvent>(&tp, Some(q)).map_err(|e| format!("publish {ev_topic}: {e:?}"))?;
        Ok(LifecycleServices {
            change: DualServer::new(ctx, node, &svc("change_state"), &ty("ChangeState"))?,
            get: DualServer::new(ctx, node, &svc("get_state"), &ty("GetState"))?,
            states: DualServer::new(ctx, node, &svc("get_available_states"), &ty("GetAvailableStates"))?,
            transitions: DualServer::new(ctx, node, &svc("get_available_transitions"), &ty("GetAvailableTransitions"))?,
            // rcl_lifecycle / rclpy serve ~/get_transition_graph with GetAvailableTransitions
            // (lifecycle_msgs has no GetTransitionGraph; same empty request and response)
            graph: DualServer::new(ctx, node, &svc("get_transition_graph"), &ty("GetAvailableTransitions"))?,
            events,
            stats,
        })
    }

    /// Serves on thread `ros-lifecycle` until `stop`; `records` are the control thread's.
    pub fn spawn(self, records: Receiver<Record>, stop: Arc<AtomicBool>) -> Result<std::thread::JoinHandle<()>, String> {
        std::thread::Builder::new().name("ros-lifecycle".into()).spawn(move || self.serve(&records, &stop)).map_err(|e| e.to_string())
    }

    fn publish(&self, r: Record) {
        match r {
            Record::Done(t) => {
                let now = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0);
                for e in events_of(t, now) {
                    if let Err(err) = self.events.publish(e) {
                        tracing::warn!("lifecycle: transition event not published: {err:?}");
                    }
                }
                let (from, _, to) = t.path();
                tracing::info!("lifecycle: {} ({} → {})", t.label(), from.label(), to.label());
            }
            Record::Refused(id) => tracing::warn!("lifecycle: transition {id} refused by the control thread"),
        }
    }

    fn serve(mut self, records: &Receiver<Record>, stop: &AtomicBool) {
        let Ok(poll) = Poll::new() else {
            tracing::error!("lifecycle services: mio poll failed; not served");
            return;
        };
        let reg = poll.registry();
        let ok = self.change.register(reg, Token(0)).is_ok()
            && self.get.register(reg, Token(1)).is_ok()
            && self.states.register(reg, Token(2)).is_ok()
            && self.transitions.register(reg, Token(3)).is_ok()
            && self.graph.register(reg, Token(4)).is_ok();
        if !ok {
            tracing::error!("lifecycle services: mio register failed; not served");
            return;
        }
        let mut poll = poll;
        let mut ev = Events::with_capacity(16);
        loop {
            while let Ok(r) = records.try_recv() {
                self.publish(r);
            }
            if stop.load(Ordering::Relaxed) {
                return;
            }
            let _ = poll.poll(&mut ev, Some(Duration::from_millis(50)));
            self.answer_all(records);
        }
    }

    fn answer_all(&mut self, records: &Receiver<Record>) {
        let stats = self.stats.clone();
        let link = &stats.lifecycle;
        let n = self.get.name().to_string();
        self.get.answer_pending(|layout, _| {
            let s = link.state();
            tracing::debug!(layout = layout.name(), "service {n}: {}", s.label());
            GetStateResponse { current_state: state_msg(s) }
        });
        self.states.answer_pending(|_, _| GetAvailableStatesResponse { available_states: LifecycleState::ALL.iter().map(|s| state_msg(*s)).collect() });
        self.transitions.answer_pending(|_, _| TransitionsResponse { available_transitions: Transition::available_from(link.state()).map(describe).collect() });
        self.graph.answer_pending(|_, _| TransitionsResponse { available_transitions: transition_graph() });
        // change_state last: it waits for the control thread and publishes the events
        let mut pending = Vec::new();
        let n = self.change.name().to_string();
        self.change.answer_pending(|layout, r| {
            let from = link.state();
            let success = match Transition::requested(from, r.transition.id, &r.transition.label) {
                Err(e) => {
                    tracing::warn!(layout = layout.name(), "service {n}: refused: {e}");
                    false
                }
                Ok(t) => {
                    link.request.store(t.id(), Ordering::Release);
                    let end = Instant::now() + ANSWER_WITHIN;
                    let mut outcome = None;
                    while outcome.is_none() && Instant::now() < end {
                        match records.recv_timeout(Duration::from_millis(20)) {
                            Ok(rec) => {
                                if rec == Record::Done(t) || rec == Record::Refused(t.id()) {
                                    outcome = Some(rec == Record::Done(t));
                                }
                                pending.push(rec);
                            }
                            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
                            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
                        }
                    }
                    let ok = outcome.unwrap_or(false);
                    if outcome.is_none() {
                        tracing::warn!("service {n}: no answer from the control thread within {:.1} s", ANSWER_WITHIN.as_secs_f64());
                    }
                    tracing::info!(layout = layout.name(), "service {n}: {} → {}", t.label(), if ok { "done" } else { "failed" });
                    ok
                }
            };
            ChangeStateResponse { success }
        });
        for r in pending {
            self.publish(r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustdds::serialization::to_writer_with_rep_id;
    use rustdds::RepresentationIdentifier as Rep;

    fn cdr<T: Serialize>(v: &T) -> Vec<u8> {
        let mut b = Vec::new();
        to_writer_with_rep_id(&mut b, v, Rep::CDR_LE).unwrap();
        b
    }

    /// Oracle: the CDR bytes rclpy writes for `ChangeState.Request(transition=
    /// Transition(id=3, label='activate'))` (uint8, pad 3, uint32 length 9, "activate\0").
    #[test]
    fn change_state_request_layout() {
        let b = cdr(&ChangeStateRequest { transition: TransitionMsg { id: 3, label: "activate".into() } });
        assert_eq!(b, [3, 0, 0, 0, 9, 0, 0, 0, b'a', b'c', b't', b'i', b'v', b'a', b't', b'e', 0]);
    }

    #[test]
    fn graph_has_each_transition_and_one_success_per_intermediate_state() {
        let g = transition_graph();
        assert_eq!(g.len(), 7 + 5);
        let shut: Vec<_> = g.iter().filter(|d| d.transition.label == "transition_success" && d.start_state.label == "shuttingdown").collect();
        assert_eq!(shut.len(), 1);
        assert_eq!(shut[0].goal_state.label, "finalized");
        assert!(g.iter().any(|d| d.transition.id == 3 && d.start_state.label == "inactive" && d.goal_state.label == "activating"));
    }

    #[test]
    fn events_of_activate_are_rcl_pair() {
        let [a, b] = events_of(Transition::Activate, 7);
        assert_eq!((a.transition.id, a.start_state.id, a.goal_state.id), (3, 2, 13));
        assert_eq!((b.transition.id, b.transition.label.as_str(), b.start_state.id, b.goal_state.id), (30, "transition_success", 13, 3));
    }
}
