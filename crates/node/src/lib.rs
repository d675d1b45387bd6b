//! ROS 2 I/O layer (owned by the ROS work). Entry points called by the `hybrid-smc` binary.
use std::process::ExitCode;

pub fn controller_main(_args: Vec<String>) -> ExitCode {
    eprintln!("hybrid-smc controller: not implemented yet");
    ExitCode::from(2)
}
pub fn sim_main(_args: Vec<String>) -> ExitCode {
    eprintln!("hybrid-smc sim: not implemented yet");
    ExitCode::from(2)
}
pub fn demo_main(_args: Vec<String>) -> ExitCode {
    eprintln!("hybrid-smc demo: not implemented yet");
    ExitCode::from(2)
}
