//! One pipeline (issue 12): `hybrid-smc simulate` and the controller node run the same
//! tick. A measurement stream recorded from simulate's closed loop on the paper scenario
//! is fed to the node's pipeline — configured the node's way (`--ros-args -p …` from the
//! scenario's `controller:` section, `node::controller::configure`), the samples turned
//! into the messages the simulator node publishes and read back the node's way
//! (`validate::joint_state` by name, the wrench conversion of the intake) — and the two
//! torque sequences must be identical to the last bit.
use std::path::PathBuf;

use hybrid_smc::simulate::scenario::Scenario;
use hybrid_smc::simulate::session::Session;
use node::msgs;

struct Recorded {
    now_ns: i64,
    seq: u64,
    t: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    effort: Vec<f64>,
    force: [f64; 3],
    publish: bool,
    tau: Vec<f64>,
}

#[test]
fn simulate_and_the_node_give_the_same_torques_bit_for_bit() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/scenarios/paper.yaml");
    let sc = Scenario::load(&path).unwrap();
    // simulate's closed loop, recorded
    let mut s = Session::new(&sc).unwrap();
    let mut rec = Vec::new();
    for _ in 0..1500 {
        let effort = s.tau.clone();
        let tick = s.tick();
        let m = s.measurement();
        rec.push(Recorded {
            now_ns: tick.now_ns,
            seq: tick.seq,
            t: m.t,
            q: m.q.clone(),
            v: m.v.clone(),
            effort,
            force: m.force,
            publish: tick.out.publish,
            tau: tick.out.command.tau().to_vec(),
        });
        s.advance().unwrap();
    }
    assert_eq!(s.pipe.supervisor().state(), safety::State::Running);

    // the node's pipeline, configured from the command line as the demo starts it
    let mut args = vec!["--ros-args".to_string()];
    for (k, v) in &sc.controller_overrides {
        args.push("-p".into());
        args.push(format!("{k}:={v}"));
    }
    let c = node::controller::configure(&args).unwrap_or_else(|(m, _)| panic!("{m}"));
    let (_, pipeline) = control::build(&c.values, c.urdf.clone()).unwrap();
    let mut lp = node::controller::ControlLoop::new(pipeline, std::sync::Arc::new(node::controller::Stats::default()));
    let names: Vec<String> = c.urdf.joint_names().to_vec();
    for (k, r) in rec.iter().enumerate() {
        let stamp = msgs::Time::from_secs(r.t);
        let js_msg = msgs::JointState {
            header: msgs::Header { stamp, frame_id: String::new() },
            name: names.clone(),
            position: r.q.clone(),
            velocity: r.v.clone(),
            effort: r.effort.clone(),
        };
        let mut js = node::validate::joint_state(&js_msg, &names, f64::NEG_INFINITY).unwrap();
        js.arrival_ns = r.now_ns;
        let w_msg = msgs::WrenchStamped {
            header: msgs::Header { stamp, frame_id: "ft_sensor".into() },
            wrench: msgs::Wrench { force: msgs::Vector3 { x: r.force[0], y: r.force[1], z: r.force[2] }, torque: msgs::Vector3 { x: 0.0, y: 0.0, z: 0.0 } },
        };
        let w = node::controller::intake::wrench_sample(&w_msg, r.now_ns);
        let out = lp.period(r.now_ns, r.seq, &js, &w, false);
        assert_eq!(out.publish, r.publish, "period {k}: publish");
        let same = out.command.tau().iter().zip(&r.tau).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "period {k}: node {:?} vs simulate {:?}", out.command.tau(), r.tau);
    }
    // the run moved and pressed: not a trivially equal stream
    let first = &rec[0].tau;
    assert!(rec.iter().any(|r| r.tau.iter().zip(first).any(|(a, b)| (a - b).abs() > 1.0)), "the torque never changed");
}
