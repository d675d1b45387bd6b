//! `hybrid-smc model` (owned by the arm work).
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_a: Args) -> ExitCode {
    eprintln!("hybrid-smc model: not implemented yet");
    ExitCode::from(2)
}
