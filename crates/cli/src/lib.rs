//! The `hybrid-smc` executable's subcommands, one module each (the binary, `main.rs`,
//! only dispatches): `model`, `simulate` (the closed loop with the deployed tick, no
//! DDS), `demo` (the two nodes as processes over DDS); the nodes themselves and the
//! ROS 2 client commands are in crate `node`.
pub mod demo;
pub mod model;
pub mod simulate;
