//! `ros2 param set` at run time for the controller (issue 4 item 5).
//!
//! Live: the rows of the parameter table marked so (`control::params::TABLE`, runtime
//! "yes"): the setpoint limits, the default ramp `setpoint.ramp_time`, and the gains
//! `gains.c`, `wm`, `alpha`, `beta` (Algorithm 1 laws), `k2`. Every other parameter
//! keeps refusing changes ("applied at start only").
//!
//! Path of a change: the parameter services (`crate::param_service`, thread
//! `ros-params`) → ros2-client's parameter store → validator: the table's type and range
//! (as at start) → the whole candidate through the same checks as at start
//! ([`control::Config::from_values`]) and the run-time rules
//! ([`control::Config::live_change_allowed`]) → set action: [`ControllerLive::apply`]
//! hands the values over — setpoint rules to the receiver thread (single-slot mailbox),
//! gains and ramp-rate limits to the control thread through a lock-free hand-over
//! (`crate::handoff`: the control thread pays one atomic load per period and applies a
//! new value between two steps, allocation-free: `hybrid::Controller::set_gains`).
use std::sync::{Arc, Mutex};

use control::{Config, LiveControl};

use super::snapshot::SetpointRules;
use crate::dds::Mailbox;
use crate::handoff::Writer;
use crate::params::{LiveParams, Value, Values};

/// The receiver's share of a configuration.
pub fn setpoint_rules(cfg: &Config) -> SetpointRules {
    SetpointRules { lim: cfg.setpoint_limits(), default_ramp: cfg.params.sp_ramp }
}

/// The controller's [`LiveParams`]: current values, and where changes go.
pub struct ControllerLive {
    state: Mutex<(Values, Config)>,
    urdf: arm::Model,
    rules: Arc<Mailbox<SetpointRules>>,
    control: Mutex<Writer<LiveControl>>,
}

impl ControllerLive {
    pub fn new(vals: Values, cfg: Config, urdf: arm::Model, rules: Arc<Mailbox<SetpointRules>>, control: Writer<LiveControl>) -> ControllerLive {
        ControllerLive { state: Mutex::new((vals, cfg)), urdf, rules, control: Mutex::new(control) }
    }

    /// The current values with `changes`, checked as a whole (as at start).
    fn candidate(&self, cur: &(Values, Config), changes: &[(&str, Value)]) -> Result<(Values, Config), String> {
        let mut vals = cur.0.clone();
        for (name, v) in changes {
            vals.set(name, v.clone()).map_err(|e| e.to_string())?;
        }
        let cfg = Config::from_values(&vals, &self.urdf).map_err(|e| e.to_string())?;
        cur.1.live_change_allowed(&cfg)?;
        Ok((vals, cfg))
    }

    /// The configuration in use now.
    pub fn current(&self) -> Config {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).1.clone()
    }
}

impl LiveParams for ControllerLive {
    fn check(&self, name: &str, v: &Value) -> Result<(), String> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.0.get(name) == Some(v) {
            return Ok(());
        }
        self.candidate(&st, &[(name, v.clone())]).map(|_| ())
    }

    fn check_together(&self, changes: &[(&str, Value)]) -> Result<(), String> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        self.candidate(&st, changes).map(|_| ())
    }

    fn apply(&self, name: &str, v: &Value) -> Result<(), String> {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.0.get(name) == Some(v) {
            return Ok(()); // the declaration at start, or no change
        }
        let (vals, cfg) = self.candidate(&st, &[(name, v.clone())])?;
        let old = std::mem::replace(&mut *st, (vals, cfg));
        let new = &st.1;
        if setpoint_rules(new) != setpoint_rules(&old.1) {
            self.rules.put(setpoint_rules(new));
        }
        if new.live() != old.1.live() {
            self.control.lock().unwrap_or_else(|e| e.into_inner()).write(new.live());
        }
        drop(st);
        tracing::info!("parameter '{name}' set to {v} at run time");
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (ControllerLive, Arc<Mailbox<SetpointRules>>, crate::handoff::Reader<LiveControl>) {
        let urdf = format!("{}/../../config/arm4dof.urdf", env!("CARGO_MANIFEST_DIR"));
        let args: Vec<String> = ["--ros-args", "-p", &format!("urdf:={urdf}")].iter().map(|s| s.to_string()).collect();
        let c = super::super::configure(&args).unwrap_or_else(|(m, _)| panic!("{m}"));
        let rules = Arc::new(Mailbox::new(setpoint_rules(&c.cfg)));
        let (w, r) = crate::handoff::channel(c.cfg.live());
        (ControllerLive::new(c.values, c.cfg, c.urdf, rules.clone(), w), rules, r)
    }

    #[test]
    fn changes_reach_the_receiver_and_the_control_thread() {
        let (live, rules, mut lb) = setup();
        assert!(lb.newer().is_none());
        // the start values are accepted without hand-over (the store declares them)
        live.check("gains.k2", &Value::Double(30.0)).unwrap();
        live.apply("gains.k2", &Value::Double(30.0)).unwrap();
        assert!(lb.newer().is_none());
        assert_eq!(rules.get().0, 0);
        live.apply("gains.k2", &Value::Double(12.0)).unwrap();
        let lc = lb.newer().expect("handed over");
        assert_eq!(lc.gains.k2, 12.0);
        assert_eq!(rules.get().0, 0, "gains do not touch the receiver's rules");
        live.apply("limits.force_rate_max", &Value::Double(50.0)).unwrap();
        assert_eq!(rules.get().1.lim.max_force_rate, 50.0);
        assert_eq!(lb.newer().expect("rate limit for the control thread").sp_rate.max_force_rate, 50.0);
        live.apply("setpoint.ramp_time", &Value::Double(0.5)).unwrap();
        assert_eq!(rules.get().1.default_ramp, 0.5);
        assert!(lb.newer().is_none(), "the default ramp is the receiver's only");
        assert_eq!(live.current().params.k2, 12.0);
    }

    #[test]
    fn cross_parameter_rules_refuse_with_the_reason() {
        let (live, _, mut lb) = setup();
        let e = live.check("limits.force_min", &Value::Double(70.0)).unwrap_err();
        assert!(e.contains("above limits.force_max 60"), "{e}");
        let e = live.check("limits.workspace", &Value::DoubleArray(vec![1.0, 0.0, -1.0, 1.0])).unwrap_err();
        assert!(e.contains("x_min ≤ x_max"), "{e}");
        let e = live.check("limits.workspace", &Value::DoubleArray(vec![0.0, 1.0])).unwrap_err();
        assert!(e.contains("4 elements"), "{e}");
        let e = live.check("limits.ramp_time_max", &Value::Double(0.1)).unwrap_err();
        assert!(e.contains("setpoint.ramp_time"), "{e}");
        let e = live.check("gains.beta", &Value::DoubleArray(vec![0.5, 0.5, 1.0])).unwrap_err();
        assert!(e.contains("gains.beta") && e.contains("[0.5, 1)"), "{e}");
        let e = live.check("gains.wm", &Value::DoubleArray(vec![1.0])).unwrap_err();
        assert!(e.contains("gains.wm") && e.contains("3 (one per q1 joint)"), "{e}");
        assert!(live.apply("gains.alpha", &Value::DoubleArray(vec![0.5, 1.5, 1.5])).is_err());
        assert!(lb.newer().is_none(), "nothing handed over after refusals");
        // each alone is fine against the current values, together they cross
        let both = [("limits.force_min", Value::Double(50.0)), ("limits.force_max", Value::Double(40.0))];
        for (n, v) in &both {
            live.check(n, v).unwrap();
        }
        let e = live.check_together(&both).unwrap_err();
        assert!(e.contains("above limits.force_max 40"), "{e}");
        live.check_together(&[("limits.force_min", Value::Double(5.0)), ("limits.force_max", Value::Double(40.0))]).unwrap();
        assert_eq!(live.current().params.alpha, vec![1.5, 1.5, 1.5]);
    }
}
