//! `hybrid-smc call …`: a small ROS 2 client for users without a ROS 2 installation
//! (and for the end-to-end tests), on ros2-client with the same service mapping as the
//! nodes' servers.
//!
//! ```text
//! hybrid-smc call rearm            # /hybrid_smc_controller/rearm  (std_srvs/srv/Trigger)
//! hybrid-smc call reset            # /constrained_arm_sim/reset    (std_srvs/srv/Trigger)
//! hybrid-smc call /arm1/hybrid_smc_controller/rearm --timeout 10
//! ```
//!
//! Prints `success: <bool>` and `message: <text>`. Exit code 0 = success true, 1 = the
//! service answered success false, 2 = bad command line, 3 = no answer (no such service
//! on the domain, or no reply within `--timeout`).
use std::process::ExitCode;
use std::time::Duration;

use ros2_client::{Client, NodeOptions, ServiceMapping, ServiceTypeName};

use crate::dds;
use crate::msgs::{TriggerRequest, TriggerResponse};
use crate::params::RosArgs;

const CALL_USAGE: &str = "usage: hybrid-smc call <rearm | reset | /absolute/service/name> [--ns /namespace] [--timeout SECONDS]\n\
  rearm = <ns>/hybrid_smc_controller/rearm, reset = <ns>/constrained_arm_sim/reset (std_srvs/srv/Trigger).\n\
  Exit 0: success true; 1: success false; 2: usage; 3: no answer within the timeout (default 10 s).";

/// A client participant: a node with a unique name, no parameter services, no rosout.
pub(crate) fn client_node(prefix: &str) -> Result<(ros2_client::Context, ros2_client::Node), String> {
    let name = format!("{prefix}_{}", std::process::id());
    let ra = RosArgs { node_name: Some(name.clone()), ..Default::default() };
    dds::open_node(&ra, &name, NodeOptions::new().enable_rosout(false).start_parameter_services(false))
}

/// Runs `fut` on a current-thread runtime next to the node's spinner; `None` on timeout.
pub(crate) fn run_with_spinner<F: std::future::Future>(spinner: ros2_client::Spinner, timeout: Duration, fut: F) -> Result<Option<F::Output>, String> {
    let rt = tokio::runtime::Builder::new_current_thread().enable_all().build().map_err(|e| format!("tokio: {e}"))?;
    Ok(rt.block_on(async move {
        let task = tokio::spawn(spinner.spin());
        let r = tokio::time::timeout(timeout, fut).await.ok();
        task.abort();
        r
    }))
}

/// Expands `rearm` / `reset` to the node-private service names in `ns`.
pub fn service_name(what: &str, ns: &str) -> String {
    let ns = ns.trim_end_matches('/');
    match what {
        "rearm" => format!("{ns}/{}/rearm", crate::controller::NODE_NAME),
        "reset" => format!("{ns}/{}/reset", crate::sim_node::NODE_NAME),
        other => other.to_string(),
    }
}

/// Calls a std_srvs/srv/Trigger service; `Ok(None)` = no answer within `timeout`.
pub fn call_trigger(service: &str, timeout: Duration) -> Result<Option<TriggerResponse>, String> {
    let (_ctx, mut node) = client_node("hybrid_smc_call")?;
    let client: Client<TriggerRequest, TriggerResponse> = node
        .create_client(
            ServiceMapping::Enhanced,
            &dds::topic_name(service)?,
            &ServiceTypeName::new("std_srvs", "Trigger"),
            crate::qos::RELIABLE10,
            crate::qos::RELIABLE10,
        )
        .map_err(|e| format!("client {service}: {e:?}"))?;
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    let fut = async {
        client.wait_for_service(&node).await;
        // matched; give the reliable writer a moment to learn the reader's locators
        tokio::time::sleep(Duration::from_millis(50)).await;
        client.async_call_service(TriggerRequest::default()).await
    };
    match run_with_spinner(spinner, timeout, fut)? {
        None => Ok(None),
        Some(Ok(r)) => Ok(Some(r)),
        Some(Err(e)) => Err(format!("call {service}: {e:?}")),
    }
}

/// `hybrid-smc call …`
pub fn call_main(args: Vec<String>) -> ExitCode {
    crate::init_logging();
    let mut what = None;
    let mut ns = "/".to_string();
    let mut timeout = 10.0f64;
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "-h" | "--help" => {
                println!("{CALL_USAGE}");
                return ExitCode::SUCCESS;
            }
            "--ns" | "--timeout" if i + 1 >= args.len() => {
                eprintln!("hybrid-smc call: {} needs a value\n{CALL_USAGE}", args[i]);
                return ExitCode::from(2);
            }
            "--ns" => {
                ns = args[i + 1].clone();
                if !ns.starts_with('/') {
                    ns.insert(0, '/');
                }
                i += 1;
            }
            "--timeout" => {
                match args[i + 1].parse::<f64>() {
                    Ok(t) if t.is_finite() && t > 0.0 && t <= 3600.0 => timeout = t,
                    _ => {
                        eprintln!("hybrid-smc call: --timeout '{}' is not a number of seconds in (0, 3600]", args[i + 1]);
                        return ExitCode::from(2);
                    }
                }
                i += 1;
            }
            a if what.is_none() && !a.starts_with('-') => what = Some(a.to_string()),
            a => {
                eprintln!("hybrid-smc call: unexpected argument '{a}'\n{CALL_USAGE}");
                return ExitCode::from(2);
            }
        }
        i += 1;
    }
    let Some(what) = what else {
        eprintln!("hybrid-smc call: which service?\n{CALL_USAGE}");
        return ExitCode::from(2);
    };
    let service = service_name(&what, &ns);
    if !service.starts_with('/') {
        eprintln!("hybrid-smc call: '{what}' is neither rearm, reset nor an absolute service name\n{CALL_USAGE}");
        return ExitCode::from(2);
    }
    match call_trigger(&service, Duration::from_secs_f64(timeout)) {
        Ok(Some(r)) => {
            println!("service: {service}\nsuccess: {}\nmessage: {}", r.success, r.message);
            if r.success {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Ok(None) => {
            eprintln!("hybrid-smc call: no answer from {service} within {timeout} s (is the node running on this ROS_DOMAIN_ID?)");
            ExitCode::from(3)
        }
        Err(e) => {
            eprintln!("hybrid-smc call: {e}");
            ExitCode::from(3)
        }
    }
}
