//! `hybrid-smc simulate` (owned by the controller work).
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_a: Args) -> ExitCode {
    eprintln!("hybrid-smc simulate: not implemented yet");
    ExitCode::from(2)
}
