//! `hybrid-smc`: one executable, one subcommand per job.
//!
//! Each subcommand lives in its own module; `main` only dispatches and maps errors to
//! exit codes (2 = bad input or configuration, 1 = runtime failure / not converged).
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
    #[command(disable_help_flag = true)]
    Controller {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// ROS 2 node `constrained_arm_sim` (accepts `--ros-args ...`).
    #[command(disable_help_flag = true)]
    Sim {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Call a std_srvs/Trigger service of the nodes: `call rearm`, `call reset` (a ROS 2 client without ROS 2).
    #[command(disable_help_flag = true)]
    Call {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// `param list | get NAME... | set NAME:=VALUE...` on a node's parameter services (ros2-client).
    #[command(disable_help_flag = true)]
    Param {
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
    /// Start sim and controller as two processes over DDS and report convergence.
    Demo(demo::DemoArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.cmd {
        Cmd::Model(a) => model::run(a),
        Cmd::Simulate(a) => simulate::run(a),
        Cmd::Controller { args } => node::controller_main(args),
        Cmd::Sim { args } => node::sim_main(args),
        Cmd::Demo(a) => demo::demo_main(a),
        Cmd::Call { args } => node::call_main(args),
        Cmd::Param { args } => node::param_main(args),
    }
}
