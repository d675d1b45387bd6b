//! Run-time changes of the tick's parameters (`ros2 param set` in the node): what the
//! tick takes over between two updates ([`LiveControl`], `Copy`), and the rules a
//! candidate parameter set must meet besides the start-up checks.
use hybrid::LiveGains;
use safety::SetpointLimits;

use crate::config::Config;

/// What the tick takes over between two updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveControl {
    pub gains: LiveGains,
    /// Ramp-rate limits of the tick's setpoint backstop.
    pub sp_rate: SetpointLimits,
}

impl Config {
    /// The tick's share of this configuration.
    pub fn live(&self) -> LiveControl {
        LiveControl { gains: LiveGains::from_config(&self.law), sp_rate: self.setpoint_limits() }
    }

    /// May the running tick (configured by `self`) switch to `cand`, a complete candidate
    /// that passed [`Config::from_values`]? Only the live parameters may differ (the node
    /// refuses the others before asking); WM/α/β only with an Algorithm 1 law; with
    /// declared bounds, the gain conditions must still hold.
    pub fn live_change_allowed(&self, cand: &Config) -> Result<(), String> {
        let (a, b) = (&self.law, &cand.law);
        if !b.law.is_algorithm1() && (a.wm != b.wm || a.alpha != b.alpha || a.beta != b.beta) {
            return Err(format!("gains.wm/alpha/beta belong to Algorithm 1; law '{}' does not use them", b.law));
        }
        if b.bounds.is_some() && !hybrid::gains::report(b).all_hold() {
            return Err("with these gains the declared gain conditions (eq. 4 / eq. 10, gains.bounds.*) no longer hold".into());
        }
        Ok(())
    }
}
