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

/// The deployed supervisor configuration (the controller parameter table's defaults,
/// crate `control`) with a 5-period watchdog, which the tests below count on.
pub fn cfg() -> SafetyConfig {
    let v = params::Values::defaults(control::TABLE).unwrap();
    let mut c = control::Config::from_values(&v, &model()).unwrap().safety;
    c.watchdog.max_age_periods = 5.0;
    c
}

/// A test harness: one sample per period arriving exactly at `now`.
pub struct Rig {
    pub sup: Supervisor,
    pub model: arm::Model,
    pub data: arm::Data,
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
        let m = model();
        Rig {
            sup: Supervisor::new(c, &m).expect("config"),
            data: arm::Data::new(&m),
            model: m,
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
            Some(t) if d.run_law => self.finish(Some(&t)),
            _ => self.finish(None),
        };
        (d, c)
    }
    /// `Supervisor::finish` on the rig's model.
    pub fn finish(&mut self, law: Option<&[f64]>) -> Command {
        *self.sup.finish(&self.model, &mut self.data, law)
    }
    /// `Supervisor::shutdown` on the rig's model.
    pub fn shutdown(&mut self) -> Command {
        *self.sup.shutdown(&self.model, &mut self.data)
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
