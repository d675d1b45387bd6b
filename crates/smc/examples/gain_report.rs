//! Prints gain-condition reports: `cargo run -p smc --example gain_report`
use smc::gains::{check_algorithm1, check_observer, check_per_channel, Alg1Bounds, B11Bounds};
use smc::{ObserverParams, SuboptimalParams};

fn main() {
    let b = Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 };
    println!("{}", check_algorithm1(&SuboptimalParams::new(5.0, 2.0, 0.5), &b));
    println!("{}", check_algorithm1(&SuboptimalParams::new(3.0, 2.0, 0.5), &b));
    let b11 = B11Bounds::from_matrix(2, &[2.0, 0.5, 0.5, 1.0]).unwrap();
    let p = [SuboptimalParams::new(4.0, 2.0, 0.5), SuboptimalParams::new(10.0, 2.0, 0.5)];
    println!("{}", check_per_channel(&p, &[1.0, 1.0], &b11).unwrap());
    let b11 = B11Bounds::from_matrix(2, &[1.0, 0.8, 0.8, 1.0]).unwrap();
    let op = ObserverParams { alg: SuboptimalParams::new(20.0, 2.0, 0.5), p: 2.0, gamma: 10.0, cz: 5.0 };
    println!("{}", check_observer(&[op, op], &[1.0, 1.0], &b11).unwrap());
}
