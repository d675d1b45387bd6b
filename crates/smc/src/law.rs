//! Law selection at configuration time without allocation: the [`SlidingLaw`] trait, the
//! [`Channel`] enum over all laws, and [`MultiLaw`], up to [`MAX_CHANNELS`] channels.
//!
//! Proposition 1 of the paper (§3, eq. 5–10) is a `MultiLaw` whose channels are all
//! `SecondOrder` (Algorithm 1 per component of x); here the gains WM, α, β are per
//! component (ALGORITHM.md §5 "Gains per component"). The observer of eq. (11–13) with a
//! diagonal P is a `MultiLaw` of `Observer` channels.

use crate::baseline::{FirstOrder, FirstOrderParams, SuperTwisting, SuperTwistingParams};
use crate::observer::{Observer, ObserverParams};
use crate::suboptimal::{Suboptimal, SuboptimalParams};
use crate::{SmcError, StepFlags, MAX_CHANNELS};
use serde::{Deserialize, Serialize};

/// A per-channel, per-sample sliding-mode law.
pub trait SlidingLaw {
    /// One sample: sliding variable `s` measured at t_k, period `dt` → control to hold
    /// until t_k+1 (stabilising sign included; see the crate docs). Never panics; always
    /// returns a finite value.
    fn control(&mut self, s: f64, dt: f64) -> f64;
    /// Back to the initial state (the next sample is a new t = 0).
    fn reset(&mut self);
    /// Flags of the last `control` call.
    fn flags(&self) -> StepFlags;
}

impl SlidingLaw for Suboptimal {
    fn control(&mut self, s: f64, _dt: f64) -> f64 {
        self.step(s)
    }
    fn reset(&mut self) {
        Suboptimal::reset(self)
    }
    fn flags(&self) -> StepFlags {
        Suboptimal::flags(self)
    }
}

impl SlidingLaw for Observer {
    fn control(&mut self, s: f64, dt: f64) -> f64 {
        self.step(s, dt)
    }
    fn reset(&mut self) {
        Observer::reset(self)
    }
    fn flags(&self) -> StepFlags {
        Observer::flags(self)
    }
}

impl SlidingLaw for FirstOrder {
    fn control(&mut self, s: f64, _dt: f64) -> f64 {
        self.step(s)
    }
    fn reset(&mut self) {}
    fn flags(&self) -> StepFlags {
        FirstOrder::flags(self)
    }
}

impl SlidingLaw for SuperTwisting {
    fn control(&mut self, s: f64, dt: f64) -> f64 {
        self.step(s, dt)
    }
    fn reset(&mut self) {
        SuperTwisting::reset(self)
    }
    fn flags(&self) -> StepFlags {
        SuperTwisting::flags(self)
    }
}

/// Which law, without its gains (for reports and command-line selection).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawKind {
    /// Algorithm 1 (eq. 3–4) on s directly.
    SecondOrder,
    /// Algorithm 1 on the observer error (eq. 11–13).
    Observer,
    /// First-order sign / boundary layer.
    FirstOrder,
    /// Super-twisting.
    SuperTwisting,
}

/// The configuration of one channel: the law and its gains. Serialises as
/// `{ law: second-order, wm: .., alpha: .., beta: .. }` etc.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "law", rename_all = "kebab-case")]
pub enum LawConfig {
    /// Algorithm 1 on s.
    SecondOrder(SuboptimalParams),
    /// Algorithm 1 on the observer error.
    Observer(ObserverParams),
    /// First-order.
    FirstOrder(FirstOrderParams),
    /// Super-twisting.
    SuperTwisting(SuperTwistingParams),
}

impl LawConfig {
    /// The law without gains.
    pub fn kind(&self) -> LawKind {
        match self {
            LawConfig::SecondOrder(_) => LawKind::SecondOrder,
            LawConfig::Observer(_) => LawKind::Observer,
            LawConfig::FirstOrder(_) => LawKind::FirstOrder,
            LawConfig::SuperTwisting(_) => LawKind::SuperTwisting,
        }
    }
}

/// One channel of any law (enum dispatch, `Copy`, no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Channel {
    /// Algorithm 1 on s.
    SecondOrder(Suboptimal),
    /// Algorithm 1 on the observer error.
    Observer(Observer),
    /// First-order.
    FirstOrder(FirstOrder),
    /// Super-twisting.
    SuperTwisting(SuperTwisting),
}

impl Channel {
    /// Builds and validates a channel.
    pub fn new(cfg: &LawConfig) -> Result<Self, SmcError> {
        Ok(match cfg {
            LawConfig::SecondOrder(p) => Channel::SecondOrder(Suboptimal::new(*p)?),
            LawConfig::Observer(p) => Channel::Observer(Observer::new(*p)?),
            LawConfig::FirstOrder(p) => Channel::FirstOrder(FirstOrder::new(*p)?),
            LawConfig::SuperTwisting(p) => Channel::SuperTwisting(SuperTwisting::new(*p)?),
        })
    }

    /// The law without gains.
    pub fn kind(&self) -> LawKind {
        match self {
            Channel::SecondOrder(_) => LawKind::SecondOrder,
            Channel::Observer(_) => LawKind::Observer,
            Channel::FirstOrder(_) => LawKind::FirstOrder,
            Channel::SuperTwisting(_) => LawKind::SuperTwisting,
        }
    }

    /// The last singular-point value (z1M, or eM for the observer); `None` for laws
    /// without singular points.
    pub fn extremum(&self) -> Option<f64> {
        match self {
            Channel::SecondOrder(a) => Some(a.z1m()),
            Channel::Observer(o) => Some(o.inner().z1m()),
            _ => None,
        }
    }

    /// The largest |output| of this law, if bounded (α·WM; K; `None` for super-twisting).
    pub fn max_output(&self) -> Option<f64> {
        match self {
            Channel::SecondOrder(a) => Some(a.params().max_output()),
            Channel::Observer(o) => Some(o.params().alg.max_output()),
            Channel::FirstOrder(f) => Some(f.params().k),
            Channel::SuperTwisting(_) => None,
        }
    }
}

impl SlidingLaw for Channel {
    #[inline]
    fn control(&mut self, s: f64, dt: f64) -> f64 {
        match self {
            Channel::SecondOrder(a) => a.step(s),
            Channel::Observer(o) => o.step(s, dt),
            Channel::FirstOrder(f) => f.step(s),
            Channel::SuperTwisting(st) => st.step(s, dt),
        }
    }
    fn reset(&mut self) {
        match self {
            Channel::SecondOrder(a) => a.reset(),
            Channel::Observer(o) => o.reset(),
            Channel::FirstOrder(_) => {}
            Channel::SuperTwisting(st) => st.reset(),
        }
    }
    fn flags(&self) -> StepFlags {
        match self {
            Channel::SecondOrder(a) => a.flags(),
            Channel::Observer(o) => o.flags(),
            Channel::FirstOrder(f) => f.flags(),
            Channel::SuperTwisting(st) => st.flags(),
        }
    }
}

/// Summary of one [`MultiLaw::step`]: bit i refers to channel i.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MultiStepReport {
    /// Channels whose input was non-finite (output = fallback).
    pub non_finite_mask: u32,
    /// Channels that detected a new singular point.
    pub extremum_mask: u32,
    /// Channels with a bad period or a held integrator.
    pub fault_mask: u32,
    /// `s` or `out` was shorter than the channel count: only the first `processed`
    /// channels were computed.
    pub length_mismatch: bool,
    /// Channels computed.
    pub processed: u8,
}

impl MultiStepReport {
    /// No non-finite input, no fault, no length mismatch.
    pub fn ok(&self) -> bool {
        self.non_finite_mask == 0 && self.fault_mask == 0 && !self.length_mismatch
    }
}

/// Up to [`MAX_CHANNELS`] channels, each with its own law and gains (Proposition 1 with
/// per-component gains, the observer, or a baseline). `Copy`; `step` allocates nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultiLaw {
    n: usize,
    ch: [Channel; MAX_CHANNELS],
}

const FILLER: Channel = Channel::FirstOrder(FirstOrder::filler());

impl MultiLaw {
    /// From one configuration per channel (1..=MAX_CHANNELS).
    pub fn new(cfgs: &[LawConfig]) -> Result<Self, SmcError> {
        if cfgs.is_empty() || cfgs.len() > MAX_CHANNELS {
            return Err(SmcError::ChannelCount(cfgs.len()));
        }
        let mut ch = [FILLER; MAX_CHANNELS];
        for (c, cfg) in ch.iter_mut().zip(cfgs) {
            *c = Channel::new(cfg)?;
        }
        Ok(MultiLaw { n: cfgs.len(), ch })
    }

    /// Proposition 1 with per-component gains: channel i is Algorithm 1 with
    /// `(wm[i], alpha[i], beta[i])`, all with the same detector guard per channel `guard[i]`.
    pub fn second_order(
        wm: &[f64],
        alpha: &[f64],
        beta: &[f64],
        guard: &[f64],
    ) -> Result<Self, SmcError> {
        let n = wm.len();
        same_len("alpha", alpha, n)?;
        same_len("beta", beta, n)?;
        same_len("guard", guard, n)?;
        let mut cfgs = [LawConfig::FirstOrder(FirstOrderParams { k: 1.0, phi: 0.0 }); MAX_CHANNELS];
        if n == 0 || n > MAX_CHANNELS {
            return Err(SmcError::ChannelCount(n));
        }
        for i in 0..n {
            cfgs[i] = LawConfig::SecondOrder(
                SuboptimalParams::new(wm[i], alpha[i], beta[i]).with_guard(guard[i]),
            );
        }
        Self::new(&cfgs[..n])
    }

    /// Number of channels.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Never true (at least one channel).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// One sample for all channels: `out[i] = law_i(s[i], dt)`. Allocation-free, never
    /// panics; short slices are reported, not indexed out of range.
    pub fn step(&mut self, s: &[f64], dt: f64, out: &mut [f64]) -> MultiStepReport {
        let m = self.n.min(s.len()).min(out.len());
        let mut r = MultiStepReport {
            length_mismatch: m < self.n,
            processed: m as u8,
            ..Default::default()
        };
        for (i, ((c, &si), o)) in self.ch[..m].iter_mut().zip(s).zip(out.iter_mut()).enumerate() {
            *o = c.control(si, dt);
            let f = c.flags();
            let bit = 1u32 << i;
            if f.non_finite_input {
                r.non_finite_mask |= bit;
            }
            if f.new_extremum {
                r.extremum_mask |= bit;
            }
            if f.bad_period || f.integrator_held {
                r.fault_mask |= bit;
            }
        }
        r
    }

    /// Resets every channel.
    pub fn reset(&mut self) {
        for c in &mut self.ch[..self.n] {
            c.reset();
        }
    }

    /// The channels.
    pub fn channels(&self) -> &[Channel] {
        &self.ch[..self.n]
    }

    /// The channels, mutable (e.g. to set a super-twisting integral or observer state).
    pub fn channels_mut(&mut self) -> &mut [Channel] {
        &mut self.ch[..self.n]
    }
}

fn same_len(what: &'static str, xs: &[f64], expected: usize) -> Result<(), SmcError> {
    if xs.len() == expected {
        Ok(())
    } else {
        Err(SmcError::LengthMismatch {
            what,
            got: xs.len(),
            expected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispatch_matches_direct_laws() {
        let p = SuboptimalParams::new(2.0, 1.5, 0.6);
        let mut direct = Suboptimal::new(p).unwrap();
        let mut st = SuperTwisting::new(SuperTwistingParams::new(1.0, 3.0)).unwrap();
        let mut ml = MultiLaw::new(&[
            LawConfig::SecondOrder(p),
            LawConfig::SuperTwisting(SuperTwistingParams::new(1.0, 3.0)),
        ])
        .unwrap();
        let mut out = [0.0; 2];
        for k in 0..200 {
            let s = (k as f64 * 0.1).sin();
            let r = ml.step(&[s, s], 1e-3, &mut out);
            assert!(r.ok());
            assert_eq!(out[0], direct.step(s));
            assert_eq!(out[1], st.step(s, 1e-3));
        }
    }

    #[test]
    fn short_slices_and_nan_are_reported() {
        let mut ml = MultiLaw::second_order(&[1.0, 2.0, 3.0], &[2.0; 3], &[0.5; 3], &[0.0; 3])
            .unwrap();
        let mut out = [9.0; 2];
        let r = ml.step(&[1.0, f64::NAN, 1.0], 1e-3, &mut out);
        assert!(r.length_mismatch);
        assert_eq!(r.processed, 2);
        assert_eq!(r.non_finite_mask, 0b10);
        assert_eq!(out, [-1.0, 0.0]);
        assert!(MultiLaw::new(&[]).is_err());
        assert!(MultiLaw::second_order(&[1.0; 2], &[2.0; 3], &[0.5; 2], &[0.0; 2]).is_err());
        assert!(MultiLaw::second_order(&[1.0; 9], &[2.0; 9], &[0.5; 9], &[0.0; 9]).is_err());
    }

    #[test]
    fn config_round_trips_through_serde() {
        let cfgs = vec![
            LawConfig::SecondOrder(SuboptimalParams::new(2.0, 1.5, 0.6).with_guard(1e-4)),
            LawConfig::FirstOrder(FirstOrderParams { k: 3.0, phi: 0.01 }),
            LawConfig::SuperTwisting(SuperTwistingParams::new(1.0, 2.0)),
        ];
        let js = serde_json::to_string(&cfgs).unwrap();
        assert!(js.contains("\"law\":\"second-order\""), "{js}");
        let back: Vec<LawConfig> = serde_json::from_str(&js).unwrap();
        assert_eq!(back, cfgs);
        // beta and the detector have defaults
        let c: LawConfig =
            serde_json::from_str(r#"{"law":"second-order","wm":1.0,"alpha":2.0}"#).unwrap();
        assert_eq!(c, LawConfig::SecondOrder(SuboptimalParams::new(1.0, 2.0, 0.5)));
        assert!(serde_json::from_str::<LawConfig>(r#"{"law":"second-order","wm":1}"#).is_err());
    }
}
