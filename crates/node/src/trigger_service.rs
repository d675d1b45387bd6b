//! `std_srvs/srv/Trigger` servers (`~/reset` of the simulator, `~/rearm` of the controller)
//! that answer BOTH ROS 2 service request layouts found on the same DDS topics
//! (`rq/<service>Request` / `rr/<service>Reply`, types `std_srvs::srv::dds_::Trigger_Request_`
//! / `Trigger_Response_`):
//!
//! | layout | who sends it | request payload | reply payload | client keeps a reply when |
//! |---|---|---|---|---|
//! | Fast DDS | rmw_fastrtps (ROS 2's default), rmw_connextdds, ros2-client `ServiceMapping::Enhanced` (`hybrid-smc call`) | the bare request, 1 byte (`structure_needs_at_least_one_member`), padding to 4 | the bare response | its `related_sample_identity` inline QoS names the client |
//! | Cyclone | rmw_cyclonedds | `cdds_request_header_t {uint64 guid; int64 seq}` (16 bytes) then the request: 17 bytes, padding to 20 | the same 16-byte header, echoed, then the response | the header's guid is its own (then seq picks the call) |
//!
//! **Design.** One ros2-client [`Server`] in [`ServiceMapping::Enhanced`] — that mapping
//! hands the payload to the request type's deserializer unchanged and writes whatever
//! the reply type serializes, with the request's identity as `related_sample_identity`.
//! The request type [`AnyTriggerRequest`] recognises the layout (a payload too short for
//! the 8-byte guid is the Fast DDS layout; 17 bytes or more is rmw_cyclonedds'), the
//! reply type [`TriggerReply`] answers in kind. So every request is read once, executed
//! once and answered once, in its own layout.
//!
//! Not two servers (Enhanced + `ServiceMapping::Cyclone`) on the same topics: both
//! readers get every request; the Enhanced one decodes a 17-byte Cyclone request as a
//! valid Trigger request (CDR ignores trailing bytes), so it is executed twice and the
//! Cyclone client is also sent a header-less reply; the Cyclone one fails on every
//! 1-byte Fast DDS request.
//!
//! Replies go to every client of the service (one reply topic). Each client filters them
//! as in the table; a client of the other layout may fail to decode a reply that is not
//! its own (rmw_cyclonedds and `hybrid-smc call` skip it). Before answering, the server
//! waits (at most [`REPLY_READER_WAIT`]) until the client's participant has a reader on
//! the reply topic, as the rmw servers do: a reply written before that match would be
//! lost (volatile writer).
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::service::RmwRequestId;
use ros2_client::{Context, Name, Node, NodeName, Server, ServiceMapping, ServiceTypeName};
use rustdds::mio1::{Events, Interest, Poll, Token};
use serde::de::{self, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::msgs::TriggerResponse;

/// Longest wait for the client's reply reader before answering anyway.
pub const REPLY_READER_WAIT: Duration = Duration::from_millis(500);

/// The request layout of one call.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// rmw_fastrtps / rmw_connextdds / ros2-client Enhanced: no header in the payload.
    FastDds,
    /// rmw_cyclonedds: the payload starts with `cdds_request_header_t`.
    Cyclone(CycloneHeader),
}

impl Layout {
    pub fn name(&self) -> &'static str {
        match self {
            Layout::FastDds => "Fast DDS",
            Layout::Cyclone(_) => "rmw_cyclonedds",
        }
    }
}

/// rmw_cyclonedds' `cdds_request_header_t`: the client's id (the instance handle of its
/// request writer) and the call's sequence number. Echoed in the reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CycloneHeader {
    pub guid: u64,
    pub seq: i64,
}

/// A `std_srvs/srv/Trigger` request in either layout (the request itself carries no data).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AnyTriggerRequest {
    pub layout: Layout,
}

impl Serialize for AnyTriggerRequest {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.layout {
            Layout::FastDds => {
                let mut t = s.serialize_tuple(1)?;
                t.serialize_element(&0u8)?;
                t.end()
            }
            Layout::Cyclone(h) => {
                let mut t = s.serialize_tuple(3)?;
                t.serialize_element(&h.guid)?;
                t.serialize_element(&h.seq)?;
                t.serialize_element(&0u8)?;
                t.end()
            }
        }
    }
}

impl<'de> Deserialize<'de> for AnyTriggerRequest {
    /// CDR has no lengths for tuples: read the guid; if the payload is too short for it,
    /// this is the 1-byte Fast DDS-layout request. Otherwise the header must be complete
    /// and followed by the request byte (a payload of 8..16 bytes is neither layout).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = AnyTriggerRequest;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a std_srvs/srv/Trigger request, bare (1 byte) or after rmw_cyclonedds' 16-byte header")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let guid = match seq.next_element::<u64>() {
                    Ok(Some(g)) => g,
                    // fewer than 8 bytes (the CDR reader only fails at the end of the input)
                    Ok(None) | Err(_) => return Ok(AnyTriggerRequest { layout: Layout::FastDds }),
                };
                let short = || de::Error::custom("8 to 16 bytes: neither the Fast DDS nor the rmw_cyclonedds request layout");
                let seq_no: i64 = seq.next_element()?.ok_or_else(short)?;
                let _member: u8 = seq.next_element()?.ok_or_else(short)?;
                Ok(AnyTriggerRequest { layout: Layout::Cyclone(CycloneHeader { guid, seq: seq_no }) })
            }
        }
        d.deserialize_tuple(3, V)
    }
}

/// A `std_srvs/srv/Trigger` reply in the layout of its request.
#[derive(Debug, Clone, PartialEq)]
pub struct TriggerReply {
    pub layout: Layout,
    pub response: TriggerResponse,
}

impl Serialize for TriggerReply {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.layout {
            Layout::FastDds => self.response.serialize(s),
            Layout::Cyclone(h) => {
                let mut t = s.serialize_tuple(3)?;
                t.serialize_element(&h.guid)?;
                t.serialize_element(&h.seq)?;
                t.serialize_element(&self.response)?;
                t.end()
            }
        }
    }
}

/// Needed by `ros2_client::Message` only; a server never decodes replies. Reads the
/// Fast DDS layout.
impl<'de> Deserialize<'de> for TriggerReply {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(TriggerReply { layout: Layout::FastDds, response: TriggerResponse::deserialize(d)? })
    }
}

impl ros2_client::Message for AnyTriggerRequest {}
impl ros2_client::Message for TriggerReply {}

/// A Trigger service server answering both layouts (see the module docs).
pub struct TriggerServer {
    /// Resolved service name, for the logs.
    name: String,
    /// DDS name of the reply topic (`rr/…Reply`).
    reply_topic: String,
    server: Server<AnyTriggerRequest, TriggerReply>,
    dp: rustdds::DomainParticipant,
}

impl TriggerServer {
    /// Creates the server on the node; `service` is the resolved absolute name
    /// (`/constrained_arm_sim/reset`). QoS: reliable, volatile, keep-last 10 (ROS 2's
    /// services default) for both topics.
    pub fn new(ctx: &Context, node: &mut Node, service: &str) -> Result<Self, String> {
        let name = crate::dds::topic_name(service)?;
        let server = node
            .create_server(
                ServiceMapping::Enhanced,
                &name,
                &ServiceTypeName::new("std_srvs", "Trigger"),
                crate::qos::RELIABLE10,
                crate::qos::RELIABLE10,
            )
            .map_err(|e| format!("service {service}: {e:?}"))?;
        Ok(TriggerServer { name: service.to_string(), reply_topic: reply_topic_name(&name)?, server, dp: ctx.domain_participant() })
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
        let name = self.name.clone();
        let Ok(mut poll) = Poll::new() else {
            tracing::error!("service {name}: mio poll failed; the service is not served");
            return;
        };
        if poll.registry().register(&mut self.server, Token(0), Interest::READABLE).is_err() {
            tracing::error!("service {name}: mio register failed; the service is not served");
            return;
        }
        let mut bad: u64 = 0;
        let mut ev = Events::with_capacity(8);
        while !stop.load(Ordering::Relaxed) {
            let _ = poll.poll(&mut ev, Some(Duration::from_millis(100)));
            loop {
                match self.server.receive_request() {
                    Ok(None) => break,
                    Ok(Some((id, req))) => {
                        let (success, message) = handler();
                        if success {
                            tracing::info!(layout = req.layout.name(), "service {name}: {message}");
                        } else {
                            tracing::warn!(layout = req.layout.name(), "service {name}: {message}");
                        }
                        self.wait_for_reply_reader(id);
                        let reply = TriggerReply { layout: req.layout, response: TriggerResponse { success, message } };
                        if let Err(e) = self.server.send_response(id, reply) {
                            tracing::warn!("service {name}: reply not sent: {e:?}");
                        }
                    }
                    Err(e) => {
                        // the sample is consumed; not executed, not answered
                        bad += 1;
                        if bad.is_power_of_two() {
                            tracing::warn!(count = bad, "service {name}: request ignored (neither request layout): {e:?}");
                        }
                    }
                }
            }
        }
    }

    /// Waits until a reader on the reply topic in the client's participant (the GUID
    /// prefix of the request id: the request writer, or for rmw_fastrtps the reply
    /// reader itself) is discovered; at most [`REPLY_READER_WAIT`].
    fn wait_for_reply_reader(&self, id: RmwRequestId) {
        let client = rustdds::GUID::from(id.writer_gid).prefix;
        let known = || {
            self.dp.discovered_readers().iter().any(|r| {
                r.reader_proxy.remote_reader_guid.prefix == client && r.subscription_topic_data.topic_name == self.reply_topic
            })
        };
        if known() {
            return;
        }
        let t0 = Instant::now();
        while t0.elapsed() < REPLY_READER_WAIT {
            std::thread::sleep(Duration::from_millis(5));
            if known() {
                // discovered; let the writer take the match in before writing
                std::thread::sleep(Duration::from_millis(10));
                return;
            }
        }
        tracing::debug!("service {}: the client's reply reader is not discovered after {:?}; answering anyway", self.name, REPLY_READER_WAIT);
    }
}

/// `rr/<service>Reply`, as ros2-client names it (absolute names ignore the node).
fn reply_topic_name(name: &Name) -> Result<String, String> {
    let nn = NodeName::new("/", "trigger_service").map_err(|e| format!("{e:?}"))?;
    Ok(name.to_dds_name("rr", &nn, "Reply"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustdds::serialization::{deserialize_from_cdr_with_rep_id, to_writer_with_rep_id};
    use rustdds::RepresentationIdentifier as Rep;

    fn decode(bytes: &[u8], rep: Rep) -> Result<AnyTriggerRequest, String> {
        deserialize_from_cdr_with_rep_id::<AnyTriggerRequest>(bytes, rep).map(|(r, _)| r).map_err(|e| format!("{e:?}"))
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
        let b = encode(&crate::msgs::TriggerRequest::default(), Rep::CDR_LE);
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
        let r = AnyTriggerRequest { layout: want };
        assert_eq!(encode(&r, Rep::CDR_LE).len(), 17);
        assert_eq!(decode(&encode(&r, Rep::CDR_LE), Rep::CDR_LE).unwrap(), r);
    }

    #[test]
    fn neither_layout_is_an_error() {
        for n in 8..17 {
            assert!(decode(&vec![0u8; n], Rep::CDR_LE).is_err(), "{n} bytes");
        }
    }

    #[test]
    fn replies_in_kind() {
        let resp = TriggerResponse { success: true, message: "reset to q0".into() };
        let fast = encode(&TriggerReply { layout: Layout::FastDds, response: resp.clone() }, Rep::CDR_LE);
        assert_eq!(fast, encode(&resp, Rep::CDR_LE));
        let h = CycloneHeader { guid: 0xdead_beef_0102_0304, seq: -2 };
        let cy = encode(&TriggerReply { layout: Layout::Cyclone(h), response: resp.clone() }, Rep::CDR_LE);
        // rmw_cyclonedds: uint64 guid, int64 seq, then Trigger_Response (bool at 16, string at 20)
        assert_eq!(&cy[0..8], &h.guid.to_le_bytes());
        assert_eq!(&cy[8..16], &h.seq.to_le_bytes());
        assert_eq!(cy[16], 1);
        assert_eq!(&cy[20..24], &12u32.to_le_bytes());
        assert_eq!(&cy[24..], b"reset to q0\0");
    }

    #[test]
    fn reply_topic_is_what_ros_uses() {
        let n = crate::dds::topic_name("/constrained_arm_sim/reset").unwrap();
        assert_eq!(reply_topic_name(&n).unwrap(), "rr/constrained_arm_sim/resetReply");
        let n = crate::dds::topic_name("/arm1/hybrid_smc_controller/rearm").unwrap();
        assert_eq!(reply_topic_name(&n).unwrap(), "rr/arm1/hybrid_smc_controller/rearmReply");
    }
}
