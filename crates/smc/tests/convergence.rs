//! Property tests of Algorithm 1 (paper §2, eq. 3–4) on the perturbed double integrator
//! `z1' = z2, z2' = h + d·w`, |h| < H, d1 < d < d2, with random disturbances inside the
//! bounds, random initial conditions, and gains satisfying eq. (4); control sampled at
//! T = 1 ms (zero-order hold), plant integrated exactly with substeps of 1e-4 s.

mod common;
use common::*;
use proptest::prelude::*;
use smc::gains::{check_algorithm1, contraction_factor, reaching_time_bound, Alg1Bounds};
use smc::{Suboptimal, SuboptimalParams};

const T: f64 = 1e-3;
const NSUB: usize = 10;

#[derive(Debug, Clone, Copy)]
struct Case {
    b: Alg1Bounds,
    p: SuboptimalParams,
    z0: (f64, f64),
    h: Smooth,
    d: Smooth,
    adversarial: bool,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (0.1..5.0_f64, 0.5..2.0_f64, 1.0..2.5_f64),
        (1.2..3.0_f64, 1.3..3.0_f64, 0.5..0.8_f64),
        (-1.0..1.0_f64, -1.0..1.0_f64),
        (prop::array::uniform2(-1.0..1.0_f64), prop::array::uniform2(0.5..30.0_f64), prop::array::uniform2(0.0..6.3_f64)),
        (prop::array::uniform2(-1.0..1.0_f64), prop::array::uniform2(0.5..30.0_f64), prop::array::uniform2(0.0..6.3_f64)),
        any::<bool>(),
    )
        .prop_filter_map("3αd1 > d2", |((h, d1, r), (alpha, wf, beta), z0, hs, ds, adv)| {
            let d2 = d1 * r;
            if 3.0 * alpha * d1 < 1.1 * d2 {
                return None;
            }
            let wm_req = (h / d1).max(4.0 * h / (3.0 * alpha * d1 - d2));
            Some(Case {
                b: Alg1Bounds { h, d1, d2 },
                p: SuboptimalParams::new(wf * wm_req, alpha, beta),
                z0,
                h: Smooth { amp: hs.0, om: hs.1, ph: hs.2 },
                d: Smooth { amp: ds.0, om: ds.1, ph: ds.2 },
                adversarial: adv,
            })
        })
}

/// The disturbance: smooth random, or adversarial (state/phase dependent: helps the
/// motion toward β·z1M with the largest gain, brakes the deceleration with the smallest,
/// which is the worst case of the contraction analysis).
fn disturbance(c: &Case) -> impl FnMut(f64, f64, f64, f64) -> (f64, f64) {
    let c = *c;
    move |t, _z1, _z2, w| {
        let (h, d1, d2) = (c.b.h, c.b.d1, c.b.d2);
        if c.adversarial {
            let phase1 = (w.abs() - c.p.wm).abs() < 1e-12 * c.p.wm;
            if phase1 {
                (0.99 * h * w.signum(), d2 - 1e-3 * (d2 - d1))
            } else {
                (-0.99 * h * w.signum(), d1 + 1e-3 * (d2 - d1))
            }
        } else {
            let hh = 0.99 * h * c.h.eval(t);
            let dd = 0.5 * (d1 + d2) + 0.495 * (d2 - d1) * c.d.eval(t);
            (hh, dd)
        }
    }
}

/// A same-side touch of z2 = 0 shows as an extremum pair: the control is held up to two
/// samples past the true extremum (detection from samples), reaching a velocity of about
/// 2T·a2M, which the phase-1 acceleration a1m = d1·WM − H then takes 2T·a2M/a1m to undo.
fn merge_window(c: &Case) -> f64 {
    let a1m = c.b.d1 * c.p.wm - c.b.h;
    let a2max = c.p.alpha * c.b.d2 * c.p.wm + c.b.h;
    3.0 * T * (1.0 + a2max / a1m)
}

/// Sampling perturbs a cycle from an extremum z1M: the commutation at β·z1M is late by up
/// to T at speed v ≤ sqrt(2·a1M·(1−β)·|z1M|), and the cycle starts with a speed of up to
/// 2T·a2M; relative to |z1M| both are O(sqrt(a·T²/|z1M|)), amplified by a1M/a2m into the
/// overshoot. This is that unit; the test's constant multiplies it.
fn sampling_slack(c: &Case, z1m: f64) -> f64 {
    let a1max = c.b.d2 * c.p.wm + c.b.h;
    let a2m = c.p.alpha * c.b.d1 * c.p.wm - c.b.h;
    (1.0 + a1max / a2m) * (amax(c) * T * T / z1m.abs()).sqrt()
}

fn amax(c: &Case) -> f64 {
    c.p.alpha * c.p.wm * c.b.d2 + c.b.h
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, .. ProptestConfig::default() })]

    /// Finite-time reaching of an O(T²) neighbourhood within the computed bound (the
    /// continuous-time bound of `gains::reaching_time_bound`), staying there to the end,
    /// and geometric contraction of the singular points by the computed q (plus a
    /// sampling allowance that vanishes as the extrema grow relative to a·T²).
    #[test]
    fn algorithm1_reaches_and_stays_with_contracting_extrema(c in case()) {
        prop_assert!(check_algorithm1(&c.p, &c.b).certified());
        let q = contraction_factor(&c.p, &c.b).expect("eq. 4 ⇒ q < 1");
        let (_t0, _m1, t_bound) = reaching_time_bound(&c.p, &c.b, c.z0.0, c.z0.1).unwrap();
        let mut alg = Suboptimal::new(c.p).unwrap();
        let mut plant = DoubleIntegrator { z1: c.z0.0, z2: c.z0.1, t: 0.0 };
        let t_end = 1.5 * t_bound + 1.0;
        let n = (t_end / T).ceil() as usize;
        let tr = plant.run(n, T, NSUB, |z1| alg.step(z1), disturbance(&c));
        let a = amax(&c);

        // reaches {|z1| ≤ E1·a·T², |z2| ≤ E2·a·T} by the bound and stays to the end
        let t_in = entry_time(&tr.samples, E1 * a * T * T, E2 * a * T);
        prop_assert!(t_in.is_some(), "not in the neighbourhood at the end: {:?}", tr.samples.last());
        let t_in = t_in.unwrap();
        prop_assert!(t_in <= t_bound + 10.0 * T, "entered at {t_in} s > bound {t_bound} s");
        prop_assert!(t_end - t_in >= 0.3 * t_end, "stayed only {} s", t_end - t_in);

        // the singular points contract by q while well above the sampling floor
        let ext = merged_extrema(&tr.extrema, merge_window(&c));
        let mut checked = 0;
        for w in ext.windows(2) {
            if w[0].abs() > E1 * a * T * T {
                let ratio = w[1].abs() / w[0].abs();
                let allowed = q + K_SAMPLING * sampling_slack(&c, w[0]);
                prop_assert!(ratio <= allowed, "|z1M| {} -> {}: ratio {ratio} > {allowed} (q = {q})", w[0], w[1]);
                checked += 1;
            }
        }
        // non-vacuous: a singular point above the floor is followed by another one. (A
        // start far from the origin is not enough: one lying near the switching curve
        // lands at the origin in a single swing, with its first extremum below the floor.)
        if ext.first().is_some_and(|z| z.abs() > E1 * a * T * T) {
            prop_assert!(checked >= 1, "no extremum checked");
        }
    }
}

/// The contraction check of the property test actually runs: from rest far from the
/// origin, under the adversarial disturbance, several singular points lie above the floor
/// and each contracts by q (plus the sampling allowance).
#[test]
fn contraction_is_checked_from_rest() {
    let b = Alg1Bounds { h: 1.0, d1: 0.8, d2: 1.2 };
    let (alpha, beta) = (1.5, 0.5);
    let wm = 2.0 * (b.h / b.d1).max(4.0 * b.h / (3.0 * alpha * b.d1 - b.d2));
    let zero = Smooth { amp: [0.0; 2], om: [1.0; 2], ph: [0.0; 2] };
    let c = Case { b, p: SuboptimalParams::new(wm, alpha, beta), z0: (1.0, 0.0), h: zero, d: zero, adversarial: true };
    let q = contraction_factor(&c.p, &c.b).expect("eq. 4 ⇒ q < 1");
    let mut alg = Suboptimal::new(c.p).unwrap();
    let mut plant = DoubleIntegrator { z1: c.z0.0, z2: c.z0.1, t: 0.0 };
    let tr = plant.run(20_000, T, NSUB, |z1| alg.step(z1), disturbance(&c));
    let floor = E1 * amax(&c) * T * T;
    let ext = merged_extrema(&tr.extrema, merge_window(&c));
    let mut checked = 0;
    for w in ext.windows(2).filter(|w| w[0].abs() > floor) {
        let ratio = w[1].abs() / w[0].abs();
        assert!(ratio <= q + K_SAMPLING * sampling_slack(&c, w[0]), "{} -> {}: ratio {ratio}, q = {q}", w[0], w[1]);
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} singular points above the floor {floor}: {ext:?}");
}

/// Neighbourhood: |z1| ≤ E1·a·T², |z2| ≤ E2·a·T, a = α·WM·d2 + H (the largest |z1''|).
/// Observed over 300 random cases: post-convergence sup|z1| ≤ 30·a·T², sup|z2| ≤ 5.1·a·T.
const E1: f64 = 100.0;
const E2: f64 = 20.0;
/// Multiplier of the sampling allowance (observed need over 300 cases: 0.82).
const K_SAMPLING: f64 = 2.0;

/// Extrema closer than `dt_merge` with the same sign are one singular point: with the
/// control held until the next sample, a same-side extremum (z1M' of the sign of z1M)
/// shows as a maximum immediately followed by a minimum a sample or two later (or the
/// reverse), which in continuous time is a single touch of z2 = 0. Keep the larger.
fn merged_extrema(ext: &[(f64, f64)], dt_merge: f64) -> Vec<f64> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &(t, z) in ext {
        if let Some(last) = out.last_mut() {
            if t - last.0 < dt_merge && z.signum() == last.1.signum() {
                if z.abs() > last.1.abs() {
                    last.1 = z;
                }
                last.0 = t;
                continue;
            }
        }
        out.push((t, z));
    }
    out.into_iter().map(|e| e.1).collect()
}

