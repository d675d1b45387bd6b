//! Asks a node's `get_parameters` service for one double parameter, as `ros2 param get`
//! does (in the Fast DDS request layout that ros2-client serves), and prints the value
//! and how long the answer took. Used by `tests/e2e/ros_params.sh`; run it inside
//! `../shared/tools/netns-run` like every DDS process.
//!   param_probe NODE_FQN PARAM EXPECTED TIMEOUT_S
use std::process::ExitCode;
use std::time::{Duration, Instant};

use ros2_client::rcl_interfaces::{GetParametersRequest, GetParametersResponse};
use ros2_client::{Name, NodeOptions, ServiceMapping, ServiceTypeName};

fn main() -> ExitCode {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 5 {
        eprintln!("usage: param_probe NODE_FQN PARAM EXPECTED TIMEOUT_S");
        return ExitCode::from(2);
    }
    let (fqn, param) = (a[1].as_str(), a[2].clone());
    let (Ok(expected), Ok(timeout)) = (a[3].parse::<f64>(), a[4].parse::<f64>()) else {
        eprintln!("param_probe: EXPECTED and TIMEOUT_S must be numbers");
        return ExitCode::from(2);
    };
    let ra = node::params::RosArgs::parse(&[]).expect("empty ros args");
    let (_ctx, mut nd) = match node::dds::open_node(&ra, "param_probe", NodeOptions::new()) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("param_probe: {e}");
            return ExitCode::from(1);
        }
    };
    let name = match Name::new(fqn, "get_parameters") {
        Ok(n) => n,
        Err(e) => {
            eprintln!("param_probe: service name: {e:?}");
            return ExitCode::from(2);
        }
    };
    let q = node::qos::RELIABLE10;
    let client = match nd.create_client::<GetParametersRequest, GetParametersResponse>(
        ServiceMapping::Enhanced,
        &name,
        &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
        q.clone(),
        q,
    ) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("param_probe: client: {e:?}");
            return ExitCode::from(1);
        }
    };
    let t0 = Instant::now();
    // requests sent before the service matched are lost: resend until answered
    while t0.elapsed().as_secs_f64() < timeout {
        let Ok(id) = client.send_request(GetParametersRequest { names: vec![param.clone()] }) else {
            std::thread::sleep(Duration::from_millis(100));
            continue;
        };
        let sent = Instant::now();
        while sent.elapsed() < Duration::from_millis(500) {
            if let Ok(Some((rid, resp))) = client.receive_response() {
                if rid != id {
                    continue;
                }
                let ms = sent.elapsed().as_secs_f64() * 1e3;
                let Some(v) = resp.values.first() else {
                    eprintln!("param_probe: empty answer for '{param}'");
                    return ExitCode::from(1);
                };
                println!("param_probe: {fqn} {param} = {} (type {}), answered in {ms:.1} ms", v.double_value, v.ptype);
                return if v.double_value == expected {
                    ExitCode::SUCCESS
                } else {
                    eprintln!("param_probe: expected {expected}");
                    ExitCode::from(1)
                };
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    eprintln!("param_probe: no answer from {fqn}/get_parameters within {timeout} s");
    ExitCode::from(1)
}
