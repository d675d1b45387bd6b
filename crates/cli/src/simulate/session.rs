//! The closed loop of `hybrid-smc simulate`, one control period at a time: the plant
//! (`node::sim_node::build_plant`, the simulator node's own start-up: IK start pose,
//! holding torque) and the deployed tick (`control::Pipeline`, the controller node's),
//! wired as the two programs are over DDS — the tick reads what the simulator node
//! would publish (joint state with the applied torque as effort, the wrench in the
//! sensor frame, stamps in whole nanoseconds as `builtin_interfaces/Time` carries them),
//! the plant holds the tick's command for one period (zero-order hold).
use anyhow::{anyhow, Result};

use control::{Config, Input, JointSample, Output, Pipeline, SetpointRequest, WrenchSample};
use node::sim_node::Plant;

use super::scenario::Scenario;

/// Origin of the tick's clock in a simulation (ns): any positive value (0 means "no
/// sample" for an arrival time).
pub const CLOCK_ORIGIN_NS: i64 = 1_000_000_000;

/// One control period's inputs and output, as the tick saw them.
#[derive(Debug, Clone, Copy)]
pub struct Tick {
    pub now_ns: i64,
    pub seq: u64,
    pub js: JointSample,
    pub ws: WrenchSample,
    pub out: Output,
}

/// Plant + tick.
pub struct Session {
    pub plant: Plant,
    pub pipe: Pipeline,
    pub cfg: Config,
    /// Control period T (s) and simulator steps per period.
    pub period: f64,
    pub sub: u64,
    /// The torque the plant holds now.
    pub tau: Vec<f64>,
    meas: sim::Measurement,
    seq: u64,
}

impl Session {
    pub fn new(sc: &Scenario) -> Result<Session> {
        let mut sim_values = sc.sim.clone();
        let ctl = control::Params::from_values(&sc.controller).map_err(|e| anyhow!("{e}"))?;
        let period = 1.0 / ctl.rate_hz;
        // the simulator step must divide the control period
        let dt = node::sim_node::SimParams::from_values(&sim_values).map_err(|e| anyhow!("{e}"))?.dt;
        let sub = (period / dt - 1e-9).ceil().max(1.0);
        sim_values.set("dt", params::Value::Double(period / sub)).map_err(|e| anyhow!("{e}"))?;
        let plant = node::sim_node::build_plant(&sim_values).map_err(|e| anyhow!("sim: {e}"))?;
        let urdf = node::controller::load_model(&ctl.urdf, &ctl.tool_frame).map_err(|e| anyhow!("controller: {e}"))?;
        let (cfg, mut pipe) = control::build(&sc.controller, urdf).map_err(|e| anyhow!("controller: {e}"))?;
        if let Some(t) = &sc.target {
            pipe.submit(SetpointRequest::Full(t.to_setpoint(ctl.sp_force, ctl.sp_ramp)?));
        }
        let n = plant.model.nv();
        let mut s = Session { tau: plant.hold_tau.clone(), meas: sim::Measurement::new(n), plant, pipe, cfg, period, sub: sub as u64, seq: 0 };
        if s.plant.p.preload > 0.0 {
            // the holding phase of the simulator node: one period before the first command
            s.advance().map_err(|e| anyhow!("holding phase: {e}"))?;
        }
        Ok(s)
    }

    /// The tick's clock at the plant's time.
    pub fn now_ns(&self) -> i64 {
        CLOCK_ORIGIN_NS + (self.plant.simu.time() * 1e9).round() as i64
    }

    /// One control period: sensors → tick; the new command (if any) replaces the held one.
    pub fn tick(&mut self) -> Tick {
        self.plant.simu.measure(&mut self.meas);
        let now_ns = self.now_ns();
        let stamp = node::msgs::Time::from_secs(self.meas.t).as_secs();
        self.seq += 1;
        let js = JointSample::from_slices(stamp, now_ns, &self.meas.q, &self.meas.v, Some(&self.tau));
        let ws = WrenchSample { stamp, arrival_ns: now_ns, force: self.meas.force };
        let out = self.pipe.update(&Input { now_ns, joint_seq: self.seq, joints: &js, wrench: &ws, rearm: false, live: None });
        if out.publish {
            self.tau.copy_from_slice(out.command.tau());
        }
        Tick { now_ns, seq: self.seq, js, ws, out }
    }

    /// The plant advances one control period with the held torque.
    pub fn advance(&mut self) -> Result<(), sim::SimError> {
        self.plant.simu.advance(&self.tau, self.sub as f64 * self.plant.simu.config().dt)
    }

    /// The measurement of the last tick.
    pub fn measurement(&self) -> &sim::Measurement {
        &self.meas
    }
}
