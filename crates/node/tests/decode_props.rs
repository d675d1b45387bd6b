//! Property tests of message decoding (issue 5): arbitrary bytes, and valid messages with
//! random corruption, go through the same CDR decoder RustDDS uses for every received
//! sample, then through the node's validation. Nothing panics; what validation accepts
//! is finite, complete and in model order.
use node::msgs::{Float64, Float64MultiArray, Header, HybridSetpoint, JointState, PointStamped, Time, WrenchStamped};
use node::validate::joint_state;
use proptest::prelude::*;
use rustdds::serialization::{deserialize_from_cdr_with_rep_id, to_writer_with_rep_id, RepresentationIdentifier};

fn model_names() -> Vec<String> {
    ["base_yaw", "shoulder", "elbow", "wrist_pitch"].iter().map(|s| s.to_string()).collect()
}

fn encode<T: serde::Serialize>(t: &T) -> Vec<u8> {
    let mut out = Vec::new();
    to_writer_with_rep_id(&mut out, t, RepresentationIdentifier::CDR_LE).expect("encodes");
    out
}

fn decode<T: for<'de> serde::Deserialize<'de>>(bytes: &[u8]) -> Option<T> {
    deserialize_from_cdr_with_rep_id::<T>(bytes, RepresentationIdentifier::CDR_LE).ok().map(|(t, _)| t)
}

/// The invariant of an accepted joint sample.
fn check_accepted(msg: &JointState) -> Result<(), TestCaseError> {
    if let Ok(s) = joint_state(msg, &model_names(), 0.0) {
        prop_assert_eq!(s.n, 4);
        for j in 0..4 {
            prop_assert!(s.q[j].is_finite() && s.v[j].is_finite() && s.effort[j].is_finite());
            // matched by name: the value at model index j came from the entry named j
            let i = msg.name.iter().position(|n| *n == model_names()[j]).expect("accepted sample names every joint");
            prop_assert_eq!(s.q[j], msg.position[i]);
        }
        prop_assert!(s.stamp >= 0.0);
    }
    Ok(())
}

fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![4 => -4.0..4.0f64, 1 => Just(f64::NAN), 1 => Just(f64::INFINITY), 1 => Just(f64::NEG_INFINITY), 1 => any::<f64>()]
}

fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => proptest::sample::select(vec!["base_yaw", "shoulder", "elbow", "wrist_pitch"]).prop_map(String::from),
        1 => "[a-z_]{0,12}",
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, .. ProptestConfig::default() })]

    /// Arbitrary bytes into every subscribed type: decode errors or a value, never a panic.
    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        if let Some(js) = decode::<JointState>(&bytes) { check_accepted(&js)?; }
        let _ = decode::<WrenchStamped>(&bytes);
        let _ = decode::<Float64MultiArray>(&bytes);
        let _ = decode::<Float64>(&bytes);
        let _ = decode::<PointStamped>(&bytes);
        let _ = decode::<HybridSetpoint>(&bytes);
    }

    /// A valid message, re-encoded and randomly corrupted (bytes flipped, truncated).
    #[test]
    fn corrupted_joint_states_are_decoded_or_refused(
        names in proptest::collection::vec(name(), 0..7),
        pos in proptest::collection::vec(wild(), 0..7),
        vel in proptest::collection::vec(wild(), 0..7),
        eff in proptest::collection::vec(wild(), 0..7),
        sec in any::<i32>(),
        flips in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6),
        cut in any::<usize>(),
    ) {
        let msg = JointState {
            header: Header { stamp: Time { sec, nanosec: 0 }, frame_id: "base_link".into() },
            name: names, position: pos, velocity: vel, effort: eff,
        };
        check_accepted(&msg)?;
        let mut bytes = encode(&msg);
        // round trip of the uncorrupted bytes is exact (bit for bit: NaN payloads included)
        let back: JointState = decode(&bytes).expect("decodes its own encoding");
        prop_assert_eq!(encode(&back), bytes.clone());
        for (at, x) in flips {
            if !bytes.is_empty() { let i = at % bytes.len(); bytes[i] ^= x; }
        }
        if !bytes.is_empty() { bytes.truncate(cut % (bytes.len() + 1)); }
        if let Some(js) = decode::<JointState>(&bytes) { check_accepted(&js)?; }
    }
}

