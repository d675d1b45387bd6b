//! Issue 11, "nothing dropped silently": a big-endian (CDR_BE) sample of an input type is
//! decoded like a little-endian one by the reader's adapter, and XCDR2 (which that
//! adapter does not list) is refused by RustDDS with "Unknown representation id", which
//! the node counts as `<input>_unsupported_encoding`; any other decoding failure is
//! `<input>_undecodable`. (No DDS participant: the reader's decode path, piecewise.)
use node::msgs::{Header, JointState, Time};
use node::validate::{read_error, Reject, Stream};
use rustdds::no_key::DeserializerAdapter;
use rustdds::serialization::{deserialize_from_cdr_with_rep_id, to_writer_with_rep_id, CDRDeserializerAdapter, RepresentationIdentifier as Rep};

fn sample() -> JointState {
    JointState {
        header: Header { stamp: Time { sec: 12, nanosec: 345 }, frame_id: "base".into() },
        name: vec!["base_yaw".into(), "shoulder".into(), "elbow".into(), "wrist_pitch".into()],
        position: vec![0.1, -0.2, 0.3, 1.5],
        velocity: vec![0.0, 0.5, -0.5, 0.25],
        effort: vec![],
    }
}

#[test]
fn big_endian_input_is_decoded_and_xcdr2_is_counted_not_silent() {
    let encs = <CDRDeserializerAdapter<JointState> as DeserializerAdapter<JointState>>::supported_encodings();
    assert!(encs.contains(&Rep::CDR_BE) && encs.contains(&Rep::CDR_LE), "{encs:?}");
    for x in [Rep::CDR2_LE, Rep::CDR2_BE, Rep::D_CDR2_LE, Rep::D_CDR2_BE] {
        assert!(!encs.contains(&x), "XCDR2 {x:?} is listed: then it must be decoded and tested here");
    }
    for rep in [Rep::CDR_BE, Rep::CDR_LE] {
        let mut bytes = Vec::new();
        to_writer_with_rep_id(&mut bytes, &sample(), rep).unwrap();
        let (back, _): (JointState, usize) = deserialize_from_cdr_with_rep_id(&bytes, rep).unwrap();
        assert_eq!(back, sample(), "{rep:?}");
    }
    // the text RustDDS's reader gives an unlisted encapsulation (simpledatareader.rs)
    let xcdr2 = ros2_client::error::ReadError::Deserialization {
        reason: "Unknown representation id RepresentationIdentifier { bytes: [0, 7] } , Topic = rt/joint_states, Type = …".into(),
    };
    assert_eq!(read_error(Stream::Joint, &xcdr2), Reject::JointEncoding);
    assert_eq!(read_error(Stream::Wrench, &xcdr2), Reject::WrenchEncoding);
    assert_eq!(read_error(Stream::Setpoint, &xcdr2), Reject::SetpointEncoding);
    let garbage = ros2_client::error::ReadError::Deserialization { reason: "Failed to deserialize sample bytes: eof".into() };
    assert_eq!(read_error(Stream::Joint, &garbage), Reject::JointUndecodable);
    assert_eq!(Reject::JointEncoding.name(), "joint_states_unsupported_encoding");
    assert_eq!(Reject::WrenchUndecodable.name(), "wrench_undecodable");
}
