#![allow(dead_code)]
use safety::*;

pub const MS: i64 = 1_000_000;

pub fn model() -> arm::Model {
    let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/arm4dof.urdf");
    arm::Model::from_urdf_file(p, "tool0").expect("shipped URDF")
}

/// A configuration inside every URDF limit (lower/upper: ±2.967, ±2, ±2.6, ±2.2).
pub const Q0: [f64; 4] = [0.1, 0.3, 0.5, 0.4];
pub const V0: [f64; 4] = [0.0; 4];

pub fn cfg() -> SafetyConfig {
    SafetyConfig { period_s: 0.001, ..Default::default() }
}

/// A test harness: one sample per period arriving exactly at `now`.
pub struct Rig {
    pub sup: Supervisor,
    pub now: i64,
    pub q: [f64; 4],
    pub v: [f64; 4],
    pub lambda: f64,
    pub joints_alive: bool,
    pub wrench_alive: bool,
    pub j_arr: i64,
    pub w_arr: i64,
}

impl Rig {
    pub fn new(c: &SafetyConfig) -> Rig {
        Rig {
            sup: Supervisor::new(c, &model()).expect("config"),
            now: 1_000 * MS,
            q: Q0,
            v: V0,
            lambda: 10.0,
            joints_alive: true,
            wrench_alive: true,
            j_arr: i64::MIN,
            w_arr: i64::MIN,
        }
    }
    /// Advance one period and step with `law` as the law's torque (None = law refused).
    pub fn step(&mut self, law: Option<[f64; 4]>) -> (Decision, Command) {
        self.now += MS;
        if self.joints_alive {
            self.j_arr = self.now;
        }
        if self.wrench_alive {
            self.w_arr = self.now;
        }
        let input = Input {
            now_ns: self.now,
            joints: if self.j_arr == i64::MIN { None } else { Some(Joints { q: &self.q, v: &self.v, arrival_ns: self.j_arr }) },
            wrench: if self.w_arr == i64::MIN { None } else { Some(Wrench { lambda: self.lambda, arrival_ns: self.w_arr }) },
        };
        let d = self.sup.begin(&input);
        let c = match law {
            Some(t) if d.run_law => *self.sup.finish(Some(&t)),
            _ => *self.sup.finish(None),
        };
        (d, c)
    }
    pub fn run(&mut self, k: usize, law: Option<[f64; 4]>) -> (Decision, Command) {
        let mut last = self.step(law);
        for _ in 1..k {
            last = self.step(law);
        }
        last
    }
}

pub fn gravity(q: &[f64]) -> Vec<f64> {
    let m = model();
    let mut d = arm::Data::new(&m);
    arm::compute_gravity(&m, &mut d, q).iter().copied().collect()
}
