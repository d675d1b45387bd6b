//! The hashes computed here equal the ones rosidl writes into the ROS 2 Jazzy build's
//! share/<pkg>/<kind>/<Type>.json (tests/data/rihs01.txt, copied by
//! tests/data/update-oracle.sh), for every type of the registry.

use typehash::Registry;

fn oracle() -> Vec<(String, String)> {
    let text = include_str!("data/rihs01.txt");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let (a, b) = l.split_once(' ').expect("`type hash` lines");
            (a.to_string(), b.trim().to_string())
        })
        .collect()
}

#[test]
fn hashes_equal_rosidl_for_every_registered_type() {
    let r = Registry::standard().unwrap();
    let want = oracle();
    assert!(want.len() >= 60, "oracle has {} hashes", want.len());
    let mut bad = Vec::new();
    for (name, hash) in &want {
        match r.hash(name) {
            Ok(h) if &h == hash => {}
            got => bad.push(format!("{name}: want {hash}, got {got:?}")),
        }
    }
    assert!(bad.is_empty(), "{} of {} differ:\n{}", bad.len(), want.len(), bad.join("\n"));
    // nothing in the registry goes untested
    let untested: Vec<&str> = r.type_names().filter(|n| !want.iter().any(|(w, _)| w == n)).collect();
    assert!(untested.is_empty(), "no oracle hash for {untested:?}");
}

#[test]
fn a_changed_field_changes_the_hash() {
    // the check can fail: ControllerState with its old field name hashes differently
    let own = include_str!("../../../msg/msg/ControllerState.msg");
    let old = own.replace("float64 force\n", "float64 lambda\n");
    assert_ne!(old, own);
    let mut r = Registry::standard().unwrap();
    let good = r.hash("hybrid_smc_msgs/msg/ControllerState").unwrap();
    r = Registry::new();
    for (pkg, name, text) in [
        ("builtin_interfaces", "Time", "int32 sec\nuint32 nanosec\n"),
        ("std_msgs", "Header", "builtin_interfaces/Time stamp\nstring frame_id\n"),
        ("geometry_msgs", "Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    ] {
        r.add_msg(pkg, name, text).unwrap();
    }
    r.add_msg("hybrid_smc_msgs", "ControllerState", &old).unwrap();
    assert_ne!(r.hash("hybrid_smc_msgs/msg/ControllerState").unwrap(), good);
}

#[test]
fn user_data_is_reps_key_value() {
    let r = Registry::standard().unwrap();
    let u = r.user_data_for_dds_type("sensor_msgs::msg::dds_::JointState_").unwrap();
    let want = oracle().into_iter().find(|(n, _)| n == "sensor_msgs/msg/JointState").unwrap().1;
    assert_eq!(u, format!("typehash={want};"));
    assert!(r.user_data_for_dds_type("std_srvs::srv::dds_::Trigger_Request_").is_some());
    assert!(r.user_data_for_dds_type("unknown_msgs::msg::dds_::Nothing_").is_none());
}
