//! What a ROS 2 graph sees of the two nodes (issue 10). Every endpoint `hybrid-smc sim`
//! and `hybrid-smc controller` announce carries USER_DATA `typehash=RIHS01_…;` with the
//! hash rosidl gives its type (REP 2016; the hashes come from the oracle file of crate
//! typehash, copied from a ROS 2 Jazzy build). Without that USER_DATA every Jazzy tool
//! warns once per endpoint. `/clock` has one type, rosgraph_msgs/msg/Clock: upstream
//! ros2-client subscribed it as builtin_interfaces/msg/Time in every node.
//!
//! Their logs reach `/rosout` (rcl_interfaces/msg/Log) at their severity, named after
//! the node, through rcl's rosout QoS (a transient-local reader started before them
//! gets them). A force setpoint from a best-effort writer (`ros2 topic pub
//! --qos-reliability best_effort`) reaches the controller: out of limits, it is refused
//! with a WARN on /rosout.
//!
//! Starts both programs and watches their discovery data from a plain RustDDS
//! participant. It opens DDS participants, so it re-runs itself inside
//! ../shared/tools/netns-run (or $NETNS_RUN) unless it already is inside one.

use std::{
    collections::BTreeMap,
    process::{Child, Command, Stdio},
    time::{Duration, Instant},
};

use rustdds::{
    no_key::{DataReader, DataWriter},
    policy::{Durability, History, Reliability},
    CDRDeserializerAdapter, CDRSerializerAdapter, DomainParticipant, DomainParticipantStatusEvent, QosPolicyBuilder, RTPSEntity, StatusEvented, TopicKind,
};
use ros2_client::entities_info::{decode_participant_entities_info, DiscoveryLayout};
use rustdds::RepresentationIdentifier;
use serde::{Deserialize, Serialize};

#[derive(Serialize)]
struct Float64 {
    data: f64,
}

/// rcl_interfaces/msg/Log as it is on the wire.
#[derive(Debug, Deserialize)]
#[allow(dead_code)]
struct Log {
    sec: i32,
    nanosec: u32,
    level: u8,
    name: String,
    msg: String,
    file: String,
    function: String,
    line: u32,
}

const TEST: &str = "every_endpoint_announces_its_type_hash_and_clock_has_one_type";

#[test]
fn every_endpoint_announces_its_type_hash_and_clock_has_one_type() {
    in_netns(TEST, exercise);
}

/// `ros_discovery_info` is published in Jazzy's Gid layout by default and in Humble's
/// with `HYBRID_SMC_ROS_DISTRO=humble` (vendor/ros2-client/HYBRID_SMC_PATCH.md).
#[test]
fn ros_discovery_info_follows_the_configured_layout() {
    in_netns("ros_discovery_info_follows_the_configured_layout", || {
        discovery_layout(None, DiscoveryLayout::Jazzy);
        discovery_layout(Some("humble"), DiscoveryLayout::Humble);
    });
}

fn in_netns(test: &str, body: fn()) {
    if std::env::var("NETNS_RUN_INSIDE").as_deref() == Ok("1") {
        body();
        return;
    }
    let netns = std::env::var("NETNS_RUN")
        .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/tools/netns-run").to_string());
    assert!(std::path::Path::new(&netns).exists(), "no netns-run at {netns} (set NETNS_RUN)");
    let out = Command::new("timeout")
        .args(["120", &netns])
        .arg(std::env::current_exe().unwrap())
        .args([test, "--exact", "--nocapture", "--test-threads=1"])
        .output()
        .expect("run the test under netns-run");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("{text}");
    assert!(out.status.success(), "child failed: {text}");
    assert!(text.contains("1 passed"), "the child ran no test: {text}");
}

/// `pkg/msg/Type` → hash, from the oracle file (hashes rosidl wrote in a ROS 2 build).
fn oracle() -> BTreeMap<String, String> {
    include_str!("../../typehash/tests/data/rihs01.txt")
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once(' ').map(|(a, b)| (a.to_string(), b.trim().to_string())))
        .collect()
}

/// `pkg::msg::dds_::Type_` → `pkg/msg/Type`.
fn ros_type(dds: &str) -> Option<String> {
    let p: Vec<&str> = dds.split("::").collect();
    match p[..] {
        [pkg, kind, "dds_", name] => Some(format!("{pkg}/{kind}/{}", name.strip_suffix('_')?)),
        _ => None,
    }
}

struct Kill(Child);
impl Drop for Kill {
    fn drop(&mut self) {
        unsafe { libc::kill(self.0.id() as i32, libc::SIGINT) };
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) {
            if let Ok(Some(_)) = self.0.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The raw CDR payload of a sample.
struct Raw;
#[derive(Clone)]
struct RawDecoder;
impl rustdds::no_key::DeserializerAdapter<(Vec<u8>, RepresentationIdentifier)> for Raw {
    type Error = std::io::Error;
    type Decoded = (Vec<u8>, RepresentationIdentifier);
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[RepresentationIdentifier::CDR_LE, RepresentationIdentifier::CDR_BE]
    }
    fn transform_decoded(d: Self::Decoded) -> Self::Decoded {
        d
    }
}
impl rustdds::no_key::DefaultDecoder<(Vec<u8>, RepresentationIdentifier)> for Raw {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}
impl<'de> rustdds::no_key::Decode<'de, (Vec<u8>, RepresentationIdentifier)> for RawDecoder {
    type Error = std::io::Error;
    fn decode_bytes(self, b: &'de [u8], e: RepresentationIdentifier) -> Result<(Vec<u8>, RepresentationIdentifier), std::io::Error> {
        Ok((b.to_vec(), e))
    }
}

fn discovery_layout(distro: Option<&str>, want: DiscoveryLayout) {
    let observer = DomainParticipant::new(0).expect("observer participant");
    let qos = QosPolicyBuilder::new()
        .reliability(Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(100) })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
        .build();
    let topic = observer
        .create_topic("ros_discovery_info".into(), "rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_".into(), &qos, TopicKind::NoKey)
        .unwrap();
    let r: rustdds::no_key::SimpleDataReader<(Vec<u8>, RepresentationIdentifier), Raw> =
        observer.create_subscriber(&qos).unwrap().create_simple_datareader_no_key(&topic, None).unwrap();
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hybrid-smc"));
    cmd.current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .args(["controller", "--ros-args", "--params-file", "config/controller.yaml"])
        .env("RUST_LOG", "warn")
        .env_remove("ROS_DISTRO")
        .stdout(Stdio::null());
    if let Some(d) = distro {
        cmd.env("HYBRID_SMC_ROS_DISTRO", d);
    }
    let _ctl = Kill(cmd.spawn().expect("start the controller"));
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(10) {
        while let Ok(Some(s)) = r.try_take_one() {
            let (bytes, enc) = s.into_value();
            let (pei, layout) = decode_participant_entities_info(&bytes, enc, DiscoveryLayout::Jazzy).expect("a sample in a known layout");
            if pei.nodes().iter().any(|n| n.name() == "hybrid_smc_controller") {
                assert_eq!(layout, want, "HYBRID_SMC_ROS_DISTRO={distro:?}");
                println!("ros_discovery_info with HYBRID_SMC_ROS_DISTRO={distro:?}: {layout:?}, {} octets", bytes.len());
                return;
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    panic!("no ros_discovery_info naming hybrid_smc_controller (HYBRID_SMC_ROS_DISTRO={distro:?})");
}

fn start(args: &[&str]) -> Kill {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    Kill(
        Command::new(env!("CARGO_BIN_EXE_hybrid-smc"))
            .current_dir(root)
            .args(args)
            .env("RUST_LOG", "info")
            .stdout(Stdio::null())
            .spawn()
            .expect("start hybrid-smc"),
    )
}

fn exercise() {
    let observer = DomainParticipant::new(0).expect("observer participant");
    let status = observer.status_listener();
    let rosout_qos = QosPolicyBuilder::new()
        .reliability(Reliability::Reliable { max_blocking_time: rustdds::Duration::from_millis(100) })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1000 })
        .build();
    let rosout_topic = observer
        .create_topic("rt/rosout".into(), "rcl_interfaces::msg::dds_::Log_".into(), &rosout_qos, TopicKind::NoKey)
        .expect("rosout topic");
    let mut rosout: DataReader<Log, CDRDeserializerAdapter<Log>> =
        observer.create_subscriber(&rosout_qos).unwrap().create_datareader_no_key(&rosout_topic, None).expect("rosout reader");
    let be = QosPolicyBuilder::new().reliability(Reliability::BestEffort).history(History::KeepLast { depth: 1 }).build();
    let sp_topic = observer
        .create_topic("rt/hybrid_smc/force_setpoint".into(), "std_msgs::msg::dds_::Float64_".into(), &be, TopicKind::NoKey)
        .expect("setpoint topic");
    let sp: DataWriter<Float64, CDRSerializerAdapter<Float64>> =
        observer.create_publisher(&be).unwrap().create_datawriter_no_key(&sp_topic, None).expect("best-effort setpoint writer");
    let _sim = start(&["sim", "--ros-args", "--params-file", "config/sim.yaml"]);
    std::thread::sleep(Duration::from_millis(500));
    let _ctl = start(&["controller", "--ros-args", "--params-file", "config/controller.yaml"]);

    // guid → (reader?, topic, type, user data)
    let mut seen: BTreeMap<String, (bool, String, String, Vec<u8>)> = BTreeMap::new();
    let t0 = Instant::now();
    let mut last_new = Instant::now();
    while t0.elapsed() < Duration::from_secs(20) && (seen.len() < 40 || last_new.elapsed() < Duration::from_secs(2)) {
        match status.try_recv_status() {
            // (the observer's own endpoints are none of the nodes')
            Some(DomainParticipantStatusEvent::ReaderDetected { reader: e }) if e.guid.prefix == observer.guid().prefix => {}
            Some(DomainParticipantStatusEvent::WriterDetected { writer: e }) if e.guid.prefix == observer.guid().prefix => {}
            Some(DomainParticipantStatusEvent::ReaderDetected { reader: e }) => {
                seen.insert(format!("{:?}", e.guid), (true, e.topic_name, e.type_name, e.user_data));
                last_new = Instant::now();
            }
            Some(DomainParticipantStatusEvent::WriterDetected { writer: e }) => {
                seen.insert(format!("{:?}", e.guid), (false, e.topic_name, e.type_name, e.user_data));
                last_new = Instant::now();
            }
            Some(_) => {}
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    let hashes = oracle();
    let mut bad = Vec::new();
    // the DDS built-in discovery endpoints (DCPS…) are no ROS endpoints; rmw skips them too
    seen.retain(|_, v| !v.1.starts_with("DCPS"));
    for (reader, topic, ty, ud) in seen.values() {
        let kind = if *reader { "reader" } else { "writer" };
        let want = ros_type(ty).and_then(|t| hashes.get(&t)).map(|h| format!("typehash={h};"));
        let got = String::from_utf8_lossy(ud);
        match want {
            Some(w) if w == got => {}
            w => bad.push(format!("{kind} {topic} [{ty}]: USER_DATA '{got}', want {w:?}")),
        }
        if topic == "rt/clock" && ty != "rosgraph_msgs::msg::dds_::Clock_" {
            bad.push(format!("{kind} of rt/clock with type {ty}"));
        }
    }
    let topics: Vec<&str> = seen.values().map(|v| v.1.as_str()).collect();
    println!("{} ROS endpoints seen, {} bad", seen.len(), bad.len());
    for t in ["rt/joint_states", "rt/clock", "rt/rosout", "ros_discovery_info", "rt/hybrid_smc/state", "rt/parameter_events"] {
        assert!(topics.contains(&t), "no endpoint on {t} seen (saw {topics:?})");
    }
    assert!(topics.iter().any(|t| t.starts_with("rq/") && t.ends_with("get_parametersRequest")), "no parameter service seen");
    assert!(topics.iter().any(|t| t.starts_with("rq/") && t.ends_with("rearmRequest")), "no rearm service seen");
    assert!(seen.values().filter(|v| v.1 == "rt/clock").count() >= 3, "sim's writer and both nodes' readers of /clock");
    assert!(bad.is_empty(), "{} of {} endpoints wrong:\n{}", bad.len(), seen.len(), bad.join("\n"));

    // /rosout: both nodes' INFO start lines, and the controller's WARN refusing a force
    // setpoint out of limits sent by a best-effort writer
    let mut logs = Vec::new();
    let t1 = Instant::now();
    while t1.elapsed() < Duration::from_secs(8) {
        let _ = sp.write(Float64 { data: 1e6 }, None);
        while let Ok(Some(l)) = rosout.take_next_sample() {
            logs.push(l.into_value());
        }
        let info = logs.iter().any(|l| l.name == "hybrid_smc_controller" && l.level == 20 && l.msg.starts_with("controller configured"));
        let sim = logs.iter().any(|l| l.name == "constrained_arm_sim" && l.level == 20 && l.msg.starts_with("simulator started"));
        let warn = logs
            .iter()
            .any(|l| l.name == "hybrid_smc_controller" && l.level == 30 && l.msg.contains("setpoint_out_of_limits"));
        if info && sim && warn {
            println!("/rosout: {} logs, e.g. {:?}", logs.len(), logs[0]);
            return;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    panic!("/rosout lacks the expected logs; got {logs:?}");
}
