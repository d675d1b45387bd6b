//! `ros2 param set` at run time for the controller (issue 4 item 5).
//!
//! Live: the setpoint limits (`limits.force_min`, `force_max`, `workspace`,
//! `ramp_time_min`, `ramp_time_max`, `force_rate_max`, `speed_max`, `ramp_policy`), the
//! default ramp `setpoint.ramp_time`, and the gains `gains.c`, `gains.wm`, `gains.alpha`,
//! `gains.beta`, `gains.k2` (WM/α/β only with the Algorithm 1 laws). Every other
//! parameter keeps refusing changes ("applied at start only").
//!
//! Path of a change: the parameter services (`crate::param_service`, thread `ros-params`)
//! → ros2-client's parameter store → validator: the
//! table's type and range (as at start) → [`live_check`] on the whole candidate
//! configuration (cross-parameter rules, `hybrid::ControllerConfig::validate` of the
//! candidate gains, the gain conditions when bounds are declared) → set action:
//! [`ControllerLive::apply`] hands the values over — setpoint rules to the receiver
//! thread (single-slot mailbox), gains and ramp-rate limits to the control thread
//! through [`LiveBox`] (a `Copy` value in a single-slot mailbox plus a version number:
//! the control thread pays one atomic load per period and applies a new value between
//! two steps, allocation-free: `hybrid::Controller::set_gains`).
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use crate::controller::{setpoint_limits, ControllerParams, SetpointRules};
use crate::dds::Mailbox;
use crate::params::{LiveParams, Value, Values};

/// What the control thread takes over between steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveControl {
    pub gains: hybrid::LiveGains,
    /// Ramp-rate limits of the control thread's setpoint backstop.
    pub sp_rate: safety::SetpointLimits,
}

/// Hand-over to the control thread: newest [`LiveControl`] plus a version; counts of
/// what the control thread applied or refused (shown on `/diagnostics` as
/// `params.live_applied` / `params.live_refused`).
pub struct LiveBox {
    version: AtomicU64,
    slot: Mailbox<LiveControl>,
    pub applied: AtomicU64,
    pub refused: AtomicU64,
}

impl LiveBox {
    pub fn new(init: LiveControl) -> LiveBox {
        LiveBox { version: AtomicU64::new(0), slot: Mailbox::new(init), applied: AtomicU64::new(0), refused: AtomicU64::new(0) }
    }
    /// Hands a new value over (any thread).
    pub fn publish(&self, c: LiveControl) {
        self.slot.put(c);
        self.version.fetch_add(1, Ordering::Release);
    }
    /// For the control thread: the newest value if it is newer than `seen` (one atomic
    /// load when nothing changed). Allocation-free.
    #[inline]
    pub fn newer(&self, seen: &mut u64) -> Option<LiveControl> {
        let v = self.version.load(Ordering::Acquire);
        if v == *seen {
            return None;
        }
        *seen = v;
        Some(self.slot.get().1)
    }
}

/// The control thread's share of the parameters.
pub fn live_control(p: &ControllerParams, cfg: &hybrid::ControllerConfig) -> LiveControl {
    LiveControl { gains: hybrid::LiveGains::from_config(&with_live_gains(p, cfg)), sp_rate: setpoint_limits(p) }
}

/// `cfg` with the live gains (c, wm, α, β, k2) taken from the parameters `p`.
fn with_live_gains(p: &ControllerParams, cfg: &hybrid::ControllerConfig) -> hybrid::ControllerConfig {
    let mut c = cfg.clone();
    c.c = p.c.clone();
    c.wm = p.wm.clone();
    c.alpha = p.alpha.clone();
    c.beta = p.beta.clone();
    c.k2 = p.k2;
    c
}

/// The rules a complete candidate parameter set must meet at run time (the start-up
/// checks of the live parameters). `cfg` = the controller configuration in use.
pub fn live_check(p: &ControllerParams, cfg: &hybrid::ControllerConfig) -> Result<(), String> {
    if p.workspace.len() != 4 {
        return Err(format!("limits.workspace needs 4 elements [x_min, x_max, y_min, y_max], got {}", p.workspace.len()));
    }
    let w = &p.workspace;
    if !(w[0] <= w[1] && w[2] <= w[3]) {
        return Err(format!("limits.workspace {w:?}: needs x_min ≤ x_max and y_min ≤ y_max"));
    }
    if p.force_min > p.force_max {
        return Err(format!("limits.force_min {} would be above limits.force_max {}", p.force_min, p.force_max));
    }
    if p.ramp_min > p.ramp_max {
        return Err(format!("limits.ramp_time_min {} would be above limits.ramp_time_max {}", p.ramp_min, p.ramp_max));
    }
    let sc = safety::SafetyConfig { setpoints: setpoint_limits(p), ..Default::default() };
    sc.validate(None).map_err(crate::controller::translate_safety_error)?;
    if !(p.sp_ramp >= p.ramp_min && p.sp_ramp <= p.ramp_max) {
        return Err(format!(
            "setpoint.ramp_time {} is outside [limits.ramp_time_min, limits.ramp_time_max] = [{}, {}]",
            p.sp_ramp, p.ramp_min, p.ramp_max
        ));
    }
    let cand = with_live_gains(p, cfg);
    cand.validate().map_err(|e| format!("gains: {e}"))?;
    let alg1 = matches!(cfg.law, hybrid::Law::SecondOrder | hybrid::Law::SecondOrderObserver);
    if !alg1 && (cand.wm != cfg.wm || cand.alpha != cfg.alpha || cand.beta != cfg.beta) {
        return Err(format!("gains.wm/alpha/beta belong to Algorithm 1; law '{}' does not use them", cfg.law.name()));
    }
    if cand.bounds.is_some() {
        let r = hybrid::gains::report(&cand);
        if !r.all_hold() {
            return Err("with these gains the declared gain conditions (eq. 4 / eq. 10, config bounds) no longer hold".into());
        }
    }
    Ok(())
}

/// The controller's [`LiveParams`]: current values, and where changes go.
pub struct ControllerLive {
    state: Mutex<(Values, ControllerParams)>,
    cfg: hybrid::ControllerConfig,
    rules: Arc<Mailbox<SetpointRules>>,
    control: Arc<LiveBox>,
}

impl ControllerLive {
    pub fn new(vals: Values, p: ControllerParams, cfg: hybrid::ControllerConfig, rules: Arc<Mailbox<SetpointRules>>, control: Arc<LiveBox>) -> ControllerLive {
        ControllerLive { state: Mutex::new((vals, p)), cfg, rules, control }
    }

    fn candidate(&self, cur: &Values, name: &str, v: &Value) -> Result<(Values, ControllerParams), String> {
        self.candidate_of(cur, &[(name, v.clone())])
    }

    /// The current values with `changes`, checked as a whole.
    fn candidate_of(&self, cur: &Values, changes: &[(&str, Value)]) -> Result<(Values, ControllerParams), String> {
        let mut vals = cur.clone();
        for (name, v) in changes {
            vals.0.insert(name.to_string(), v.clone());
        }
        let p = ControllerParams::from_values(&vals).map_err(|e| e.to_string())?;
        live_check(&p, &self.cfg)?;
        Ok((vals, p))
    }

    /// The parameter values in use now.
    pub fn current(&self) -> ControllerParams {
        self.state.lock().unwrap_or_else(|e| e.into_inner()).1.clone()
    }
}

impl LiveParams for ControllerLive {
    fn check(&self, name: &str, v: &Value) -> Result<(), String> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.0.get(name) == Some(v) {
            return Ok(());
        }
        self.candidate(&st.0, name, v).map(|_| ())
    }

    fn check_together(&self, changes: &[(&str, Value)]) -> Result<(), String> {
        let st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        self.candidate_of(&st.0, changes).map(|_| ())
    }

    fn apply(&self, name: &str, v: &Value) -> Result<(), String> {
        let mut st = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if st.0.get(name) == Some(v) {
            return Ok(()); // the declaration at start, or no change
        }
        let (vals, p) = self.candidate(&st.0, name, v)?;
        let old = std::mem::replace(&mut st.1, p.clone());
        st.0 = vals;
        drop(st);
        let rules = SetpointRules { lim: setpoint_limits(&p), default_ramp: p.sp_ramp };
        if rules != (SetpointRules { lim: setpoint_limits(&old), default_ramp: old.sp_ramp }) {
            self.rules.put(rules);
        }
        let lc = live_control(&p, &self.cfg);
        if lc != live_control(&old, &self.cfg) {
            self.control.publish(lc);
        }
        tracing::info!("parameter '{name}' set to {v} at run time");
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (ControllerLive, Arc<Mailbox<SetpointRules>>, Arc<LiveBox>) {
        let urdf = format!("{}/../../config/arm4dof.urdf", env!("CARGO_MANIFEST_DIR"));
        let args: Vec<String> = ["--ros-args", "-p", &format!("urdf:={urdf}")].iter().map(|s| s.to_string()).collect();
        let (_ra, p, cfg, _m, _pl) = crate::controller::configure(&args).unwrap_or_else(|(m, _)| panic!("{m}"));
        let vals = crate::params::resolve(crate::controller::CONTROLLER_PARAMS, &crate::params::RosArgs::parse(&args).unwrap(), "/x", "").unwrap();
        let rules = Arc::new(Mailbox::new(SetpointRules { lim: setpoint_limits(&p), default_ramp: p.sp_ramp }));
        let lb = Arc::new(LiveBox::new(live_control(&p, &cfg)));
        (ControllerLive::new(vals, p, cfg, rules.clone(), lb.clone()), rules, lb)
    }

    #[test]
    fn changes_reach_the_receiver_and_the_control_thread() {
        let (live, rules, lb) = setup();
        let mut seen = 0;
        assert!(lb.newer(&mut seen).is_none());
        // the start values are accepted without hand-over (the store declares them)
        live.check("gains.k2", &Value::Double(30.0)).unwrap();
        live.apply("gains.k2", &Value::Double(30.0)).unwrap();
        assert!(lb.newer(&mut seen).is_none());
        assert_eq!(rules.get().0, 0);
        live.apply("gains.k2", &Value::Double(12.0)).unwrap();
        let lc = lb.newer(&mut seen).expect("handed over");
        assert_eq!(lc.gains.k2, 12.0);
        assert_eq!(rules.get().0, 0, "gains do not touch the receiver's rules");
        live.apply("limits.force_rate_max", &Value::Double(50.0)).unwrap();
        assert_eq!(rules.get().1.lim.max_force_rate, 50.0);
        assert_eq!(lb.newer(&mut seen).expect("rate limit for the control thread").sp_rate.max_force_rate, 50.0);
        live.apply("setpoint.ramp_time", &Value::Double(0.5)).unwrap();
        assert_eq!(rules.get().1.default_ramp, 0.5);
        assert!(lb.newer(&mut seen).is_none(), "the default ramp is the receiver's only");
        assert_eq!(live.current().k2, 12.0);
    }

    #[test]
    fn cross_parameter_rules_refuse_with_the_reason() {
        let (live, _, lb) = setup();
        let e = live.check("limits.force_min", &Value::Double(70.0)).unwrap_err();
        assert!(e.contains("above limits.force_max 60"), "{e}");
        let e = live.check("limits.workspace", &Value::DoubleArray(vec![1.0, 0.0, -1.0, 1.0])).unwrap_err();
        assert!(e.contains("x_min ≤ x_max"), "{e}");
        let e = live.check("limits.workspace", &Value::DoubleArray(vec![0.0, 1.0])).unwrap_err();
        assert!(e.contains("4 elements"), "{e}");
        let e = live.check("limits.ramp_time_max", &Value::Double(0.1)).unwrap_err();
        assert!(e.contains("setpoint.ramp_time 0.3"), "{e}");
        let e = live.check("gains.beta", &Value::DoubleArray(vec![0.5, 0.5, 1.0])).unwrap_err();
        assert!(e.contains("beta[2]"), "{e}");
        let e = live.check("gains.wm", &Value::DoubleArray(vec![1.0])).unwrap_err();
        assert!(e.contains("wm"), "{e}");
        assert!(live.apply("gains.alpha", &Value::DoubleArray(vec![0.5, 1.5, 1.5])).is_err());
        let mut seen = 0;
        assert!(lb.newer(&mut seen).is_none(), "nothing handed over after refusals");
        // each alone is fine against the current values, together they cross
        let both = [("limits.force_min", Value::Double(50.0)), ("limits.force_max", Value::Double(40.0))];
        for (n, v) in &both {
            live.check(n, v).unwrap();
        }
        let e = live.check_together(&both).unwrap_err();
        assert!(e.contains("above limits.force_max 40"), "{e}");
        live.check_together(&[("limits.force_min", Value::Double(5.0)), ("limits.force_max", Value::Double(40.0))]).unwrap();
        assert_eq!(live.current().alpha, vec![1.5, 1.5, 1.5]);
    }
}
