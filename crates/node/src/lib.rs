//! ROS 2 I/O layer: message types, QoS, parameters, the fixed-rate loop, and the
//! `controller`, `sim` and `demo` executables (entry points called by `hybrid-smc`).
pub mod params;
pub mod controller;
pub mod dds;
pub mod msgs;
pub mod qos;
pub mod ros_cli;
pub mod rosout;
pub mod rt;
pub mod sim_node;
pub mod dual_service;
pub mod handoff;
pub mod param_service;
pub mod trigger_service;
pub mod validate;

pub use controller::controller_main;
pub use ros_cli::{call_main, param_main, CallArgs, ParamArgs};
pub use sim_node::sim_main;

/// tracing to stderr and (after `rosout::start`) /rosout, `RUST_LOG` or info.
/// RustDDS / ros2-client chatter (size warnings, spurious shutdown errors, the upstream
/// /clock type clash) is silenced unless `RUST_LOG` names them.
pub fn init_logging() {
    const QUIET: &str = "rustdds=error,rustdds::discovery=off,rustdds::network=off,ros2_client=error,ros2_client::node=off";
    let filter = match std::env::var("RUST_LOG") {
        Ok(f) if f.contains("rustdds") || f.contains("ros2_client") => f,
        Ok(f) if !f.is_empty() => format!("{f},{QUIET}"),
        _ => format!("info,{QUIET}"),
    };
    use tracing_subscriber::layer::SubscriberExt as _;
    use tracing_subscriber::util::SubscriberInitExt as _;
    // stderr, and /rosout once a node starts it (rosout::start)
    let _ = tracing_subscriber::registry()
        .with(tracing_subscriber::EnvFilter::new(filter))
        .with(tracing_subscriber::fmt::layer().with_writer(std::io::stderr))
        .with(rosout::RosoutLayer)
        .try_init();
}
