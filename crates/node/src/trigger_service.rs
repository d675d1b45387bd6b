//! `std_srvs/srv/Trigger` servers (`~/reset` of the simulator, `~/rearm` of the controller)
//! that answer BOTH ROS 2 service request layouts: a [`DualServer`] (see
//! `crate::dual_service` for the layouts, how a request's layout is recognised and why
//! one server, not two) on its own thread, since the handler may block.
//!
//! | layout | request payload | reply payload |
//! |---|---|---|
//! | Fast DDS | the bare request, 1 byte (`structure_needs_at_least_one_member`), padding to 4 | the bare response |
//! | Cyclone | `{uint64 guid; int64 seq}` (16 bytes) then the request: 17 bytes, padding to 20 | the same 16-byte header, echoed, then the response |
//!
//! A payload of 8..16 bytes is neither layout (logged at a limited rate, not executed).
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ros2_client::{Context, Node, ServiceTypeName};
use rustdds::mio1::{Events, Poll, Token};

pub use crate::dual_service::{CycloneHeader, Layout};
use crate::dual_service::DualServer;
use crate::msgs::{TriggerRequest, TriggerResponse};

/// A Trigger service server answering both layouts (see the module docs).
pub struct TriggerServer {
    server: DualServer<TriggerRequest, TriggerResponse>,
}

impl TriggerServer {
    /// Creates the server on the node; `service` is the resolved absolute name
    /// (`/constrained_arm_sim/reset`). QoS: ROS 2's services default.
    pub fn new(ctx: &Context, node: &mut Node, service: &str) -> Result<Self, String> {
        Ok(TriggerServer { server: DualServer::new(ctx, node, service, &ServiceTypeName::new("std_srvs", "Trigger"))? })
    }

    /// Serves on a thread of its own until `stop`: each request → `handler()` →
    /// `(success, message)` → one reply in the request's layout, logged (info when
    /// success, else warn, with the layout). `handler` may block (the controller's waits
    /// for the control thread's decision); requests queue meanwhile.
    pub fn spawn<F>(self, thread: &str, stop: Arc<AtomicBool>, handler: F) -> Result<std::thread::JoinHandle<()>, String>
    where
        F: FnMut() -> (bool, String) + Send + 'static,
    {
        std::thread::Builder::new().name(thread.into()).spawn(move || self.serve(stop, handler)).map_err(|e| e.to_string())
    }

    fn serve<F: FnMut() -> (bool, String)>(mut self, stop: Arc<AtomicBool>, mut handler: F) {
        let name = self.server.name().to_string();
        let Ok(poll) = Poll::new() else {
            tracing::error!("service {name}: mio poll failed; the service is not served");
            return;
        };
        if self.server.register(poll.registry(), Token(0)).is_err() {
            tracing::error!("service {name}: mio register failed; the service is not served");
            return;
        }
        let mut poll = poll;
        let mut ev = Events::with_capacity(8);
        while !stop.load(Ordering::Relaxed) {
            let _ = poll.poll(&mut ev, Some(Duration::from_millis(100)));
            self.server.answer_pending(|layout, _req: TriggerRequest| {
                let (success, message) = handler();
                if success {
                    tracing::info!(layout = layout.name(), "service {name}: {message}");
                } else {
                    tracing::warn!(layout = layout.name(), "service {name}: {message}");
                }
                TriggerResponse { success, message }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dual_service::{AnyRequest, Reply};
    use rustdds::serialization::{deserialize_from_cdr_with_rep_id, to_writer_with_rep_id};
    use rustdds::RepresentationIdentifier as Rep;
    use serde::Serialize;

    /// As ros2-client's Enhanced server decodes a request.
    fn decode(bytes: &[u8], rep: Rep) -> Result<AnyRequest<TriggerRequest>, String> {
        deserialize_from_cdr_with_rep_id::<AnyRequest<TriggerRequest>>(bytes, rep).map(|(r, _)| r).map_err(|e| format!("{e:?}"))
    }

    fn encode<T: Serialize>(v: &T, rep: Rep) -> Vec<u8> {
        let mut b = vec![];
        to_writer_with_rep_id(&mut b, v, rep).unwrap();
        b
    }

    #[test]
    fn fast_dds_layout_is_the_short_payload() {
        for p in [&[0u8][..], &[0, 0, 0, 0], &[7, 0, 0]] {
            assert_eq!(decode(p, Rep::CDR_LE).unwrap().layout, Layout::FastDds, "{p:?}");
        }
        // what ros2-client's Enhanced client (hybrid-smc call) sends
        let b = encode(&TriggerRequest::default(), Rep::CDR_LE);
        assert_eq!(b, vec![0]);
        assert_eq!(decode(&b, Rep::CDR_LE).unwrap().layout, Layout::FastDds);
    }

    #[test]
    fn cyclone_layout_header_little_and_big_endian() {
        let mut p = vec![];
        p.extend_from_slice(&0x1122_3344_5566_7788u64.to_le_bytes());
        p.extend_from_slice(&5i64.to_le_bytes());
        p.push(0);
        let want = Layout::Cyclone(CycloneHeader { guid: 0x1122_3344_5566_7788, seq: 5 });
        assert_eq!(decode(&p, Rep::CDR_LE).unwrap().layout, want);
        p.extend_from_slice(&[0, 0, 0]); // padding to 4
        assert_eq!(decode(&p, Rep::CDR_LE).unwrap().layout, want);
        let mut q = vec![];
        q.extend_from_slice(&0x1122_3344_5566_7788u64.to_be_bytes());
        q.extend_from_slice(&5i64.to_be_bytes());
        q.push(0);
        assert_eq!(decode(&q, Rep::CDR_BE).unwrap().layout, want);
        // serialize ∘ deserialize
        let r = AnyRequest { layout: want, request: TriggerRequest::default() };
        assert_eq!(encode(&r, Rep::CDR_LE).len(), 17);
        assert_eq!(decode(&encode(&r, Rep::CDR_LE), Rep::CDR_LE).unwrap(), r);
    }

    #[test]
    fn neither_layout_is_an_error() {
        // 1..=4 bytes: the 1-byte request (+ padding); 17 or more: header + request
        for n in 5..17 {
            assert!(decode(&vec![0u8; n], Rep::CDR_LE).is_err(), "{n} bytes");
        }
        assert!(decode(&[], Rep::CDR_LE).is_err());
    }

    #[test]
    fn replies_in_kind() {
        let resp = TriggerResponse { success: true, message: "reset to q0".into() };
        let fast = encode(&Reply { layout: Layout::FastDds, response: resp.clone() }, Rep::CDR_LE);
        assert_eq!(fast, encode(&resp, Rep::CDR_LE));
        let h = CycloneHeader { guid: 0xdead_beef_0102_0304, seq: -2 };
        let cy = encode(&Reply { layout: Layout::Cyclone(h), response: resp.clone() }, Rep::CDR_LE);
        // rmw_cyclonedds: uint64 guid, int64 seq, then Trigger_Response (bool at 16, string at 20)
        assert_eq!(&cy[0..8], &h.guid.to_le_bytes());
        assert_eq!(&cy[8..16], &h.seq.to_le_bytes());
        assert_eq!(cy[16], 1);
        assert_eq!(&cy[20..24], &12u32.to_le_bytes());
        assert_eq!(&cy[24..], b"reset to q0\0");
    }
}
