//! Service servers that answer BOTH ROS 2 service request layouts found on the same DDS
//! topics (`rq/<service>Request` / `rr/<service>Reply`, types `<pkg>::srv::dds_::<T>_Request_`
//! / `_Response_`): the nodes' `std_srvs/srv/Trigger` services (`crate::trigger_service`)
//! and their six `rcl_interfaces` parameter services (`crate::param_service`).
//!
//! | layout | who sends it | request payload | reply payload | client keeps a reply when |
//! |---|---|---|---|---|
//! | Fast DDS | rmw_fastrtps (ROS 2's default), rmw_connextdds, ros2-client `ServiceMapping::Enhanced` (`hybrid-smc call` / `param`) | the bare request | the bare response | its `related_sample_identity` inline QoS names the client |
//! | Cyclone | rmw_cyclonedds | `cdds_request_header_t {uint64 guid; int64 seq}` (16 bytes) then the request | the same 16-byte header, echoed, then the response | the header's guid is its own (then seq picks the call) |
//!
//! **Design.** One ros2-client [`Server`] per service in [`ServiceMapping::Enhanced`] —
//! that mapping hands the payload to the request type's deserializer unchanged and
//! writes whatever the reply type serializes, with the request's identity as
//! `related_sample_identity`. The request type [`AnyRequest`] takes the whole payload and
//! recognises the layout ([`decode`]), the reply type [`Reply`] answers in kind. So every
//! request is read once, executed once and answered once, in its own layout.
//!
//! **Telling the layouts apart ([`decode`]).** Neither the payload length (the requests
//! of the parameter services have variable length) nor the inline QoS can do it:
//! rmw_fastrtps sends a `related_sample_identity` with its requests but ros2-client's
//! Enhanced client (`hybrid-smc param`) sends none, like rmw_cyclonedds, and ros2-client's
//! `Server` does not say whether there was one. So the payload is parsed twice: as the bare
//! request, and (if it has 16 bytes or more) as the request after the 16-byte header. A
//! parse counts only if it reads the whole payload (what is left is less than 4 bytes, the
//! most the RTPS payload padding adds). Fast DDS wins when both parse.
//!
//! Failure modes, by construction rare: (1) an rmw_cyclonedds request is misread as the
//! Fast DDS layout only if the low 32 bits of its guid (the leading CDR sequence length
//! of the bare-request parse) are a small count AND the rest of the payload then parses
//! exactly as that many elements; rmw_cyclonedds' guid is the instance handle of its
//! request writer, a pseudo-random 64-bit number (Cyclone DDS generates instance handles
//! with a keyed cipher), so this is on the order of 1 in 10⁹ per client. The request would
//! be answered without the header, which that client drops: it times out; a retry (new
//! seq) parses the same way, a new client (new guid) does not. (2) A Fast DDS request
//! that also parses after a 16-byte "header" (e.g. `get_parameters` of two empty names) is
//! answered correctly, by the tie rule. (3) A payload that parses neither way is consumed,
//! not executed, not answered, and logged at a limited rate.
//!
//! **Byte order.** The parses need the payload's CDR byte order, which only the
//! deserializer ros2-client hands us knows: it is read from the deserializer's type name
//! (cdr-encoding's `CdrDeserializer<BigEndian>` / `<LittleEndian>`); a unit test
//! (`big_endian_requests_via_rustdds`) fails if that ever stops working. Every ROS 2
//! middleware writes little-endian CDR on little-endian hosts.
//!
//! Not two servers (Enhanced + `ServiceMapping::Cyclone`) on the same topics: both
//! readers get every request; the Enhanced one may decode a Cyclone request as a valid
//! request of its own (CDR ignores trailing bytes; for Trigger it always does), so it is
//! executed twice and the Cyclone client is also sent a header-less reply; the Cyclone one
//! fails on the Fast DDS requests or misreads them.
//!
//! Replies go to every client of the service (one reply topic). Each client filters them
//! as in the table; a client of the other layout may fail to decode a reply that is not
//! its own (rmw_cyclonedds and `hybrid-smc call` / `param` skip it). Before answering,
//! the server waits (at most [`REPLY_READER_WAIT`]) until the client's participant has a
//! reader on the reply topic, as the rmw servers do: a reply written before that match
//! would be lost (volatile writer).
use std::fmt;
use std::marker::PhantomData;
use std::time::{Duration, Instant};

use ros2_client::service::RmwRequestId;
use ros2_client::{Context, Message, Name, Node, NodeName, Server, ServiceMapping, ServiceTypeName};
use rustdds::mio1::{Interest, Registry, Token};
use rustdds::serialization::deserialize_from_cdr_with_rep_id;
use rustdds::RepresentationIdentifier as Rep;
use serde::de::{self, DeserializeOwned, SeqAccess, Visitor};
use serde::ser::SerializeTuple;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Longest wait for the client's reply reader before answering anyway.
pub const REPLY_READER_WAIT: Duration = Duration::from_millis(500);

/// Bytes of rmw_cyclonedds' request header.
const HEADER_LEN: usize = 16;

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

/// A request of type `Q` in either layout.
#[derive(Debug, Clone, PartialEq)]
pub struct AnyRequest<Q> {
    pub layout: Layout,
    pub request: Q,
}

/// Parses `payload` (CDR in byte order `rep`) as a request in either layout (module
/// docs: both parses, whole payload only, Fast DDS wins a tie).
pub fn decode<Q: DeserializeOwned>(payload: &[u8], rep: Rep) -> Result<AnyRequest<Q>, String> {
    let whole = |b: &[u8]| -> Option<Q> {
        match deserialize_from_cdr_with_rep_id::<Q>(b, rep) {
            Ok((q, used)) if b.len().saturating_sub(used) < 4 => Some(q),
            _ => None,
        }
    };
    if let Some(request) = whole(payload) {
        return Ok(AnyRequest { layout: Layout::FastDds, request });
    }
    if payload.len() >= HEADER_LEN {
        if let Some(request) = whole(&payload[HEADER_LEN..]) {
            let (g, s) = (payload[..8].try_into().unwrap_or([0; 8]), payload[8..16].try_into().unwrap_or([0; 8]));
            let (guid, seq) = if rep == Rep::CDR_BE { (u64::from_be_bytes(g), i64::from_be_bytes(s)) } else { (u64::from_le_bytes(g), i64::from_le_bytes(s)) };
            return Ok(AnyRequest { layout: Layout::Cyclone(CycloneHeader { guid, seq }), request });
        }
    }
    Err(format!("{} bytes: neither the Fast DDS nor the rmw_cyclonedds request layout of {}", payload.len(), std::any::type_name::<Q>()))
}

impl<Q: Serialize> Serialize for AnyRequest<Q> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.layout {
            Layout::FastDds => self.request.serialize(s),
            Layout::Cyclone(h) => {
                let mut t = s.serialize_tuple(3)?;
                t.serialize_element(&h.guid)?;
                t.serialize_element(&h.seq)?;
                t.serialize_element(&self.request)?;
                t.end()
            }
        }
    }
}

impl<'de, Q: DeserializeOwned> Deserialize<'de> for AnyRequest<Q> {
    /// Takes the whole payload byte by byte (CDR tuples carry no length: the reader stops
    /// at the end of the input; bytes need no alignment), then [`decode`]s it.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Raw;
        impl<'de> Visitor<'de> for Raw {
            type Value = Vec<u8>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a service request payload")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut v = Vec::with_capacity(64);
                // Ok(None) never comes before the end; Err = end of the input
                while let Ok(Some(b)) = seq.next_element::<u8>() {
                    v.push(b);
                }
                Ok(v)
            }
        }
        let rep = if std::any::type_name::<D>().contains("BigEndian") { Rep::CDR_BE } else { Rep::CDR_LE };
        let raw = d.deserialize_tuple(usize::MAX, Raw)?;
        decode(&raw, rep).map_err(de::Error::custom)
    }
}

/// A reply in the layout of its request.
#[derive(Debug, Clone, PartialEq)]
pub struct Reply<A> {
    pub layout: Layout,
    pub response: A,
}

impl<A: Serialize> Serialize for Reply<A> {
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
impl<'de, A: Deserialize<'de>> Deserialize<'de> for Reply<A> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(Reply { layout: Layout::FastDds, response: A::deserialize(d)? })
    }
}

impl<Q: Message> Message for AnyRequest<Q> {}
impl<A: Message> Message for Reply<A> {}

/// A server of service type `Q` → `A` answering both layouts (module docs).
pub struct DualServer<Q: Message + Clone + 'static, A: Message + Clone + 'static> {
    /// Resolved service name, for the logs.
    name: String,
    /// DDS name of the reply topic (`rr/…Reply`).
    reply_topic: String,
    server: Server<AnyRequest<Q>, Reply<A>>,
    dp: rustdds::DomainParticipant,
    /// Requests that parsed in neither layout.
    ignored: u64,
    _t: PhantomData<(Q, A)>,
}

impl<Q: Message + Clone + 'static, A: Message + Clone + 'static> DualServer<Q, A> {
    /// Creates the server on the node; `service` is the resolved absolute name
    /// (`/constrained_arm_sim/reset`). QoS: reliable, volatile, keep-last 10 (ROS 2's
    /// services default) for both topics.
    pub fn new(ctx: &Context, node: &mut Node, service: &str, ty: &ServiceTypeName) -> Result<Self, String> {
        let name = crate::dds::topic_name(service)?;
        let server = node
            .create_server(ServiceMapping::Enhanced, &name, ty, crate::qos::RELIABLE10, crate::qos::RELIABLE10)
            .map_err(|e| format!("service {service}: {e:?}"))?;
        Ok(DualServer { name: service.to_string(), reply_topic: reply_topic_name(&name)?, server, dp: ctx.domain_participant(), ignored: 0, _t: PhantomData })
    }

    /// The resolved service name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Registers the request reader with a mio poll (readable = requests may be waiting).
    pub fn register(&mut self, registry: &Registry, token: Token) -> std::io::Result<()> {
        registry.register(&mut self.server, token, Interest::READABLE)
    }

    /// Takes every waiting request and answers each with `handler(layout, request)`, in
    /// the request's layout. `handler` may block (requests queue meanwhile). Returns the
    /// number answered.
    pub fn answer_pending<F: FnMut(Layout, Q) -> A>(&mut self, mut handler: F) -> usize {
        let mut n = 0;
        loop {
            match self.server.receive_request() {
                Ok(None) => return n,
                Ok(Some((id, req))) => {
                    let response = handler(req.layout, req.request);
                    self.wait_for_reply_reader(id);
                    if let Err(e) = self.server.send_response(id, Reply { layout: req.layout, response }) {
                        tracing::warn!("service {}: reply not sent: {e:?}", self.name);
                    }
                    n += 1;
                }
                Err(e) => {
                    // the sample is consumed; not executed, not answered
                    self.ignored += 1;
                    if self.ignored.is_power_of_two() {
                        tracing::warn!(count = self.ignored, "service {}: request ignored (neither request layout): {e:?}", self.name);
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
    let nn = NodeName::new("/", "dual_service").map_err(|e| format!("{e:?}"))?;
    Ok(name.to_dds_name("rr", &nn, "Reply"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::parameters::raw;
    use ros2_client::rcl_interfaces as rcl;
    use rustdds::serialization::to_writer_with_rep_id;

    pub(crate) fn encode<T: Serialize>(v: &T, rep: Rep) -> Vec<u8> {
        let mut b = vec![];
        to_writer_with_rep_id(&mut b, v, rep).unwrap();
        b
    }

    /// Through the deserializer as ros2-client calls it (byte order from the type name).
    fn via_rustdds<Q: DeserializeOwned>(b: &[u8], rep: Rep) -> Result<AnyRequest<Q>, String> {
        deserialize_from_cdr_with_rep_id::<AnyRequest<Q>>(b, rep).map(|(r, _)| r).map_err(|e| format!("{e:?}"))
    }

    fn cyclone<T: Serialize>(guid: u64, seq: i64, body: &T, rep: Rep) -> Vec<u8> {
        encode(&AnyRequest { layout: Layout::Cyclone(CycloneHeader { guid, seq }), request: body }, rep)
    }

    fn names(n: &[&str]) -> rcl::GetParametersRequest {
        rcl::GetParametersRequest { names: n.iter().map(|s| s.to_string()).collect() }
    }

    fn set_req() -> rcl::SetParametersRequest {
        let v = |p: ros2_client::ParameterValue| raw::Parameter { name: "gains.k2".into(), value: p.into() };
        rcl::SetParametersRequest {
            parameter: vec![v(ros2_client::ParameterValue::Double(20.0)), v(ros2_client::ParameterValue::DoubleArray(vec![1.0, 2.0]))],
        }
    }

    /// Guids as rmw_cyclonedds makes them (pseudo-random 64-bit), and a few edge values.
    const GUIDS: [u64; 5] = [0x9e37_79b9_7f4a_7c15, 0x0123_4567_89ab_cdef, 0xffff_ffff_ffff_ffff, 0x8000_0001_0000_0000, 0xdead_beef_cafe_f00d];

    #[test]
    fn each_parameter_request_in_both_layouts() {
        for rep in [Rep::CDR_LE, Rep::CDR_BE] {
            let g = names(&["gains.k2", "limits.force_max", ""]);
            let l = rcl::ListParametersRequest { prefixes: vec![], depth: 0 };
            let l2 = rcl::ListParametersRequest { prefixes: vec!["gains".into()], depth: 2 };
            let s = set_req();
            let bare = decode::<rcl::GetParametersRequest>(&encode(&g, rep), rep).unwrap();
            assert_eq!((bare.layout, bare.request.names.clone()), (Layout::FastDds, g.names.clone()));
            assert_eq!(decode::<rcl::ListParametersRequest>(&encode(&l, rep), rep).unwrap().layout, Layout::FastDds);
            assert_eq!(decode::<rcl::SetParametersRequest>(&encode(&s, rep), rep).unwrap().layout, Layout::FastDds);
            for (k, guid) in GUIDS.iter().enumerate() {
                let h = Layout::Cyclone(CycloneHeader { guid: *guid, seq: k as i64 + 1 });
                let r = decode::<rcl::GetParametersRequest>(&cyclone(*guid, k as i64 + 1, &g, rep), rep).unwrap();
                assert_eq!((r.layout, r.request.names), (h, g.names.clone()), "guid {guid:x}");
                let r = decode::<rcl::ListParametersRequest>(&cyclone(*guid, k as i64 + 1, &l, rep), rep).unwrap();
                assert_eq!((r.layout, r.request.depth), (h, 0));
                let r = decode::<rcl::ListParametersRequest>(&cyclone(*guid, k as i64 + 1, &l2, rep), rep).unwrap();
                assert_eq!((r.layout, r.request.prefixes, r.request.depth), (h, vec!["gains".to_string()], 2));
                let r = decode::<rcl::SetParametersRequest>(&cyclone(*guid, k as i64 + 1, &s, rep), rep).unwrap();
                assert_eq!((r.layout, r.request.parameter.len(), r.request.parameter[0].value.double_value), (h, 2, 20.0));
                let r = decode::<rcl::GetParametersRequest>(&cyclone(*guid, -3, &names(&[]), rep), rep).unwrap();
                assert_eq!(r.layout, Layout::Cyclone(CycloneHeader { guid: *guid, seq: -3 }));
            }
        }
    }

    #[test]
    fn padding_to_four_is_still_the_whole_payload() {
        let mut b = cyclone(GUIDS[0], 7, &names(&["gains.k2"]), Rep::CDR_LE);
        assert!(!b.len().is_multiple_of(4), "the test needs an unpadded payload");
        while !b.len().is_multiple_of(4) {
            b.push(0);
        }
        assert!(matches!(decode::<rcl::GetParametersRequest>(&b, Rep::CDR_LE).unwrap().layout, Layout::Cyclone(_)));
    }

    #[test]
    fn a_fast_dds_request_that_also_parses_after_16_bytes_is_fast_dds() {
        // two empty names: [2][1][0···][1][0], padded to 20 bytes as RTPS does — after 16
        // bytes, [0 0 0 0] = an empty list, the whole payload
        let mut b = encode(&names(&["", ""]), Rep::CDR_LE);
        assert_eq!(b.len(), 17);
        b.resize(20, 0);
        assert!(deserialize_from_cdr_with_rep_id::<rcl::GetParametersRequest>(&b[16..], Rep::CDR_LE).is_ok());
        let r = decode::<rcl::GetParametersRequest>(&b, Rep::CDR_LE).unwrap();
        assert_eq!((r.layout, r.request.names.len()), (Layout::FastDds, 2));
    }

    #[test]
    fn neither_layout_is_an_error() {
        // truncated, trailing garbage, too short for anything
        let mut b = encode(&names(&["gains.k2"]), Rep::CDR_LE);
        assert!(decode::<rcl::GetParametersRequest>(&b[..b.len() - 4], Rep::CDR_LE).is_err());
        b.extend_from_slice(&[1, 2, 3, 4, 5, 6, 7, 8]);
        assert!(decode::<rcl::GetParametersRequest>(&b, Rep::CDR_LE).is_err());
        assert!(decode::<rcl::GetParametersRequest>(&[1, 0], Rep::CDR_LE).is_err());
        let c = cyclone(GUIDS[1], 1, &names(&["x"]), Rep::CDR_LE);
        assert!(decode::<rcl::GetParametersRequest>(&c[..c.len() - 3], Rep::CDR_LE).is_err());
        assert!(via_rustdds::<rcl::GetParametersRequest>(&c[..20], Rep::CDR_LE).is_err());
    }

    #[test]
    fn big_endian_requests_via_rustdds() {
        // the byte order comes from the deserializer's type name: this fails if it stops
        for rep in [Rep::CDR_LE, Rep::CDR_BE] {
            let g = names(&["gains.k2"]);
            let r = via_rustdds::<rcl::GetParametersRequest>(&encode(&g, rep), rep).unwrap();
            assert_eq!((r.layout, r.request.names), (Layout::FastDds, g.names.clone()));
            let r = via_rustdds::<rcl::GetParametersRequest>(&cyclone(GUIDS[0], 9, &g, rep), rep).unwrap();
            assert_eq!((r.layout, r.request.names), (Layout::Cyclone(CycloneHeader { guid: GUIDS[0], seq: 9 }), g.names));
            let l = rcl::ListParametersRequest { prefixes: vec![], depth: 3 };
            let r = via_rustdds::<rcl::ListParametersRequest>(&cyclone(GUIDS[2], 2, &l, rep), rep).unwrap();
            assert_eq!(r.request.depth, 3, "{rep:?}");
        }
    }

    #[test]
    fn replies_in_kind() {
        let resp = rcl::GetParameterTypesResponse { values: vec![3, 8] };
        let fast = encode(&Reply { layout: Layout::FastDds, response: resp.clone() }, Rep::CDR_LE);
        assert_eq!(fast, encode(&resp, Rep::CDR_LE));
        let h = CycloneHeader { guid: 0xdead_beef_0102_0304, seq: -2 };
        let cy = encode(&Reply { layout: Layout::Cyclone(h), response: resp.clone() }, Rep::CDR_LE);
        assert_eq!(&cy[0..8], &h.guid.to_le_bytes());
        assert_eq!(&cy[8..16], &h.seq.to_le_bytes());
        assert_eq!(&cy[16..], &fast[..]);
    }

    #[test]
    fn reply_topic_is_what_ros_uses() {
        let n = crate::dds::topic_name("/constrained_arm_sim/reset").unwrap();
        assert_eq!(reply_topic_name(&n).unwrap(), "rr/constrained_arm_sim/resetReply");
        let n = crate::dds::topic_name("/arm1/hybrid_smc_controller/get_parameters").unwrap();
        assert_eq!(reply_topic_name(&n).unwrap(), "rr/arm1/hybrid_smc_controller/get_parametersReply");
    }
}
