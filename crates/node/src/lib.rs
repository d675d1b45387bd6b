//! ROS 2 I/O layer: message types, QoS, parameters, the fixed-rate loop, and the
//! `controller`, `sim` and `demo` executables (entry points called by `hybrid-smc`).
pub mod params;
pub mod controller;
pub mod dds;
pub mod msgs;
pub mod qos;
pub mod ros_cli;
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

/// tracing to stderr, `RUST_LOG` or info.
/// RustDDS / ros2-client chatter (size warnings, spurious shutdown errors, the upstream
/// /clock type clash) is silenced unless `RUST_LOG` names them.
pub fn init_logging() {
    const QUIET: &str = "rustdds=error,rustdds::discovery=off,rustdds::network=off,ros2_client=error,ros2_client::node=off";
    let filter = match std::env::var("RUST_LOG") {
        Ok(f) if f.contains("rustdds") || f.contains("ros2_client") => f,
        Ok(f) if !f.is_empty() => format!("{f},{QUIET}"),
        _ => format!("info,{QUIET}"),
    };
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::new(filter))
        .with_writer(std::io::stderr)
        .try_init();
}
