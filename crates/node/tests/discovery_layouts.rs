//! ros_discovery_info in Humble's (Gid char[24]) and Jazzy's (16 octets) layout
//! (issue 10; vendor/ros2-client/HYBRID_SMC_PATCH.md). Our encoder gives, byte for
//! byte, the samples in tests/data (which tests/python/discovery_layouts.py checks
//! against rosbags' Humble and Jazzy type stores), and our decoder reads both layouts,
//! telling them apart by length, whichever it tries first.

use ros2_client::entities_info::{
    decode_participant_entities_info, encode_participant_entities_info, DiscoveryLayout, NodeEntitiesInfo,
    ParticipantEntitiesInfo,
};
use ros2_client::{Gid, NodeName};
use rustdds::RepresentationIdentifier;

const CDR_LE_HEADER: [u8; 4] = [0, 1, 0, 0];

fn sample() -> ParticipantEntitiesInfo {
    let mut n = NodeEntitiesInfo::new(NodeName::new("/", "hybrid_smc_controller").unwrap());
    n.add_reader(Gid::from(std::array::from_fn::<u8, 16, _>(|i| 0xA0 + i as u8)));
    n.add_writer(Gid::from(std::array::from_fn::<u8, 16, _>(|i| 0xB0 + i as u8)));
    ParticipantEntitiesInfo::new(Gid::from(std::array::from_fn::<u8, 16, _>(|i| 1 + i as u8)), vec![n])
}

fn golden(name: &str) -> Vec<u8> {
    std::fs::read(format!("{}/tests/data/ros_discovery_{name}.cdr", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

#[test]
fn encodes_both_layouts_as_rosbags_does() {
    for (layout, name) in [(DiscoveryLayout::Humble, "humble"), (DiscoveryLayout::Jazzy, "jazzy")] {
        let body = encode_participant_entities_info(&sample(), layout, RepresentationIdentifier::CDR_LE).unwrap();
        let ours: Vec<u8> = CDR_LE_HEADER.iter().copied().chain(body).collect();
        assert_eq!(ours, golden(name), "{name}");
    }
}

#[test]
fn decodes_both_layouts_whichever_is_tried_first() {
    let want = sample();
    for (layout, name) in [(DiscoveryLayout::Humble, "humble"), (DiscoveryLayout::Jazzy, "jazzy")] {
        let g = golden(name);
        for prefer in [DiscoveryLayout::Humble, DiscoveryLayout::Jazzy] {
            let (got, l) = decode_participant_entities_info(&g[4..], RepresentationIdentifier::CDR_LE, prefer).unwrap();
            assert_eq!(l, layout, "{name} read with {prefer:?} first");
            assert_eq!(got.gid(), want.gid());
            assert_eq!(got.nodes(), want.nodes());
        }
    }
    // a participant without nodes, and big-endian, in both layouts
    let empty = ParticipantEntitiesInfo::new(want.gid(), vec![]);
    for layout in [DiscoveryLayout::Humble, DiscoveryLayout::Jazzy] {
        for enc in [RepresentationIdentifier::CDR_LE, RepresentationIdentifier::CDR_BE] {
            let b = encode_participant_entities_info(&empty, layout, enc).unwrap();
            assert_eq!(b.len(), layout.gid_len() + 4);
            let (got, l) = decode_participant_entities_info(&b, enc, DiscoveryLayout::Jazzy).unwrap();
            assert_eq!((l, got.gid(), got.nodes().len()), (layout, want.gid(), 0));
        }
    }
}

#[test]
fn garbage_is_an_error() {
    assert!(decode_participant_entities_info(&[1, 2, 3], RepresentationIdentifier::CDR_LE, DiscoveryLayout::Jazzy).is_err());
    let mut g = golden("jazzy")[4..].to_vec();
    g.extend_from_slice(&[7; 8]); // octets over in either reading
    assert!(decode_participant_entities_info(&g, RepresentationIdentifier::CDR_LE, DiscoveryLayout::Jazzy).is_err());
}

#[test]
fn distro_names_choose_the_layout() {
    assert_eq!(DiscoveryLayout::for_distro("humble"), DiscoveryLayout::Humble);
    assert_eq!(DiscoveryLayout::for_distro("Galactic"), DiscoveryLayout::Humble);
    assert_eq!(DiscoveryLayout::for_distro("jazzy"), DiscoveryLayout::Jazzy);
    assert_eq!(DiscoveryLayout::for_distro(""), DiscoveryLayout::Jazzy);
    assert_eq!(DiscoveryLayout::for_distro("rolling"), DiscoveryLayout::Jazzy);
}
