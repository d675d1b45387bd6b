//! `hybrid-smc`: one executable, one subcommand per job.
//!
//! Each subcommand lives in its own module (this crate's `model`, `simulate`, `demo`;
//! the nodes and the ROS 2 client commands in crate `node`), every one parsed by clap;
//! `main` only dispatches. Exit codes: 2 = bad input or configuration, 1 = runtime
//! failure / not converged.
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use hybrid_smc::{demo, model, simulate};

#[derive(Parser)]
#[command(name = "hybrid-smc", version, about = "Second-order sliding-mode hybrid force/position control of constrained manipulators")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Evaluate the URDF model at one state and print it as JSON.
    Model(model::Args),
    /// Closed loop in one process (no DDS): simulator + controller, writes summary, trace, figures.
    Simulate(simulate::Args),
    /// ROS 2 node `hybrid_smc_controller` (accepts `--ros-args ...`).
    Controller(node::controller::ControllerArgs),
    /// ROS 2 node `constrained_arm_sim` (accepts `--ros-args ...`).
    Sim(node::sim_node::SimArgs),
    /// Call a std_srvs/Trigger service of the nodes: `call rearm`, `call reset` (a ROS 2 client without ROS 2).
    Call(node::CallArgs),
    /// `param list | get NAME... | set NAME:=VALUE...` on a node's parameter services (ros2-client).
    Param(node::ParamArgs),
    /// Start sim and controller as two processes over DDS and report convergence.
    Demo(demo::DemoArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Model(a) => model::run(a),
        Cmd::Simulate(a) => simulate::run(a),
        Cmd::Controller(a) => node::controller_main(a),
        Cmd::Sim(a) => node::sim_main(a),
        Cmd::Demo(a) => demo::demo_main(a),
        Cmd::Call(a) => node::call_main(a),
        Cmd::Param(a) => node::param_main(a),
    }
}
