//! Gain-condition report of the position loop, computed once at construction.
//!
//! With declared bounds (config `bounds`: per s1 channel |F_i| < h_i, d1_i < B11ii-gain
//! < d2_i, B11 = M*⁻¹ of eq. 17–18) each channel is checked against eq. (4) with the
//! smc crate ([`smc::gains::check_algorithm1_channels`], or [`smc::gains::check_first_order`]
//! for the first-order baseline). Without bounds the report says the gains are tuned, not
//! certified.
use smc::gains::{check_algorithm1_channels, check_first_order, Alg1Bounds, GainReport};
use smc::SuboptimalParams;

use arm::MAX_DOF;

use crate::config::{ControllerConfig, Law};

/// The smc report plus per-channel verdicts (cached for the allocation-free step).
#[derive(Debug, Clone)]
pub struct GainCheck {
    pub inner: GainReport,
    holds: [bool; MAX_DOF],
    all: bool,
}

impl GainCheck {
    pub fn channel_holds(&self, i: usize) -> bool {
        self.holds.get(i).copied().unwrap_or(false)
    }
    pub fn all_hold(&self) -> bool {
        self.all
    }
}

pub fn report(cfg: &ControllerConfig) -> GainCheck {
    let n1 = cfg.n().saturating_sub(1);
    let inner = match &cfg.bounds {
        None => GainReport {
            title: "position loop: no bounds declared (config `bounds`): gains are tuned, not certified".into(),
            conditions: Vec::new(),
            notes: Vec::new(),
        },
        Some(b) => {
            let bounds: Vec<Alg1Bounds> = (0..n1).map(|i| Alg1Bounds { h: b.h[i], d1: b.d1[i], d2: b.d2[i] }).collect();
            match cfg.law {
                Law::FirstOrder => {
                    let mut r = GainReport {
                        title: "first-order baseline: reaching condition K > H/d1 per channel".into(),
                        conditions: Vec::new(),
                        notes: Vec::new(),
                    };
                    for (i, bd) in bounds.iter().enumerate() {
                        let mut ri = check_first_order(cfg.first_order_gain[i], bd);
                        for c in &mut ri.conditions {
                            c.channel = Some(i);
                        }
                        r.merge(ri);
                    }
                    r
                }
                _ => {
                    let params: Vec<SuboptimalParams> =
                        (0..n1).map(|i| SuboptimalParams::new(cfg.wm[i], cfg.alpha[i], cfg.beta[i])).collect();
                    check_algorithm1_channels(&params, &bounds).unwrap_or_else(|e| GainReport {
                        title: format!("gain check failed: {e}"),
                        conditions: Vec::new(),
                        notes: Vec::new(),
                    })
                }
            }
        }
    };
    let mut holds = [false; MAX_DOF];
    for (i, h) in holds.iter_mut().enumerate().take(n1) {
        *h = inner.channel_certified(i);
    }
    let all = inner.certified();
    GainCheck { inner, holds, all }
}
