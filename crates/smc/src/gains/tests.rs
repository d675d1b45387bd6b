//! Tests of the gain conditions (against hand-computed values and the closed loop).
use super::*;

fn p(wm: f64, alpha: f64) -> SuboptimalParams {
    SuboptimalParams::new(wm, alpha, 0.5)
}

fn cond<'a>(r: &'a GainReport, ch: Option<usize>, text: &str) -> &'a Condition {
    r.conditions
        .iter()
        .find(|c| c.channel == ch && c.text == text)
        .unwrap_or_else(|| panic!("no condition {text}"))
}

/// Hand-worked: H = 1, d1 = 0.5, d2 = 2, α = 2, WM = 5.
/// 3αd1 − d2 = 3·2·0.5 − 2 = 1 > 0; H/d1 = 2; 4H/(3αd1 − d2) = 4/1 = 4; WM = 5 > 4:
/// certified with margin 1 (25 %) on the binding condition.
#[test]
fn algorithm1_hand_case_certified() {
    let r = check_algorithm1(&p(5.0, 2.0), &Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 });
    assert!(r.certified(), "{r}");
    let c = cond(&r, None, "3α·d1 − d2 > 0");
    assert!((c.value - 1.0).abs() < 1e-15);
    let c = cond(&r, None, "WM > H/d1");
    assert_eq!((c.value, c.required), (5.0, 2.0));
    let c = cond(&r, None, "WM > 4H/(3α·d1 − d2)");
    assert!((c.required - 4.0).abs() < 1e-12);
    assert!((c.margin() - 1.0).abs() < 1e-12);
    assert!((c.relative_margin().unwrap() - 0.25).abs() < 1e-12);
    // contraction by hand: a1m = 0.5·5 − 1 = 1.5, a1M = 2·5 + 1 = 11,
    // a2m = 2·0.5·5 − 1 = 4, a2M = 2·2·5 + 1 = 21;
    // q = max(|0.5 − 0.5·1.5/21|, |0.5 − 0.5·11/4|) = max(0.4643, 0.875) = 0.875
    let q = contraction_factor(&p(5.0, 2.0), &Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 }).unwrap();
    assert!((q - 0.875).abs() < 1e-12, "q = {q}");
    let text = format!("{r}");
    assert!(text.contains("CERTIFIED"), "{text}");
    assert!(!text.contains("NOT CERTIFIED"));
}

/// Hand-worked: same bounds, WM = 3: 3 > H/d1 = 2 holds but 3 < 4 = 4H/(3αd1 − d2):
/// violated by 1 (−25 %). And α = 1.2: 3·1.2·0.5 − 2 = −0.2 < 0 → unattainable.
#[test]
fn algorithm1_hand_case_violated() {
    let b = Alg1Bounds { h: 1.0, d1: 0.5, d2: 2.0 };
    let r = check_algorithm1(&p(3.0, 2.0), &b);
    assert!(!r.certified());
    let v: Vec<_> = r.violations().collect();
    assert_eq!(v.len(), 1);
    assert_eq!(v[0].text, "WM > 4H/(3α·d1 − d2)");
    assert!((v[0].margin() + 1.0).abs() < 1e-12);
    let text = format!("{r}");
    assert!(text.contains("NOT CERTIFIED (1 of"), "{text}");
    assert!(text.contains("VIOLATED"));
    assert!(contraction_factor(&p(3.0, 2.0), &b).is_none());

    let r = check_algorithm1(&p(100.0, 1.2), &b);
    assert!(!r.certified());
    let c = cond(&r, None, "3α·d1 − d2 > 0");
    assert!((c.value + 0.2).abs() < 1e-12 && !c.holds);
    assert!(cond(&r, None, "WM > 4H/(3α·d1 − d2)").required.is_infinite());
}

#[test]
fn alpha_one_and_nan_bounds_never_certify() {
    // α = 1 violates α > 1 even with huge WM (d1 = d2 = 1 → 3·1 − 1 = 2 > 0)
    let r = check_algorithm1(&p(1e6, 1.0), &Alg1Bounds { h: 1.0, d1: 1.0, d2: 1.0 });
    assert_eq!(r.violations().count(), 1);
    let r = check_algorithm1(&p(5.0, 2.0), &Alg1Bounds { h: f64::NAN, d1: 0.5, d2: 2.0 });
    assert!(!r.certified());
    let r = check_algorithm1(&p(5.0, 2.0), &Alg1Bounds { h: 1.0, d1: 2.0, d2: 0.5 });
    assert!(!r.certified());
}

/// Hand-worked Proposition 1: B11 = [[4, 1], [−0.5, 3]], F* = [2, 1].
/// g1 = [4 − 1, 3 − 0.5] = [3, 2.5], g2 = [5, 3.5]; g*1 = 2.5, g*2 = 5;
/// 3g*1 − g*2 = 2.5; F*M = 2; F*M/g*1 = 0.8; 4F*M/(3g*1 − g*2) = 8/2.5 = 3.2.
#[test]
fn proposition1_hand_case() {
    let b = B11Bounds::from_matrix(2, &[4.0, 1.0, -0.5, 3.0]).unwrap();
    assert_eq!((b.g1(0), b.g1(1), b.g2(0), b.g2(1)), (3.0, 2.5, 5.0, 3.5));
    let r = check_proposition1(3.2, &[2.0, 1.0], &b).unwrap();
    assert!(r.certified(), "{r}"); // ≥ is non-strict in eq. (10)
    assert!((cond(&r, None, "VM >= 4F*M/(3g*1 − g*2)").required - 3.2).abs() < 1e-12);
    assert!((cond(&r, None, "VM >= F*M/g*1").required - 0.8).abs() < 1e-12);
    let r = check_proposition1(3.1, &[2.0, 1.0], &b).unwrap();
    assert!(!r.certified());
    // not dominant: [[1, 2], [2, 5]] → g1_0 = −1
    let b = B11Bounds::from_matrix(2, &[1.0, 2.0, 2.0, 5.0]).unwrap();
    let r = check_proposition1(100.0, &[1.0, 1.0], &b).unwrap();
    assert!(!r.certified());
    assert!(!cond(&r, Some(0), "g1i = B11ii − Σ|B11ij| > 0 (dominance)").holds);
}

/// Hand-worked per-channel: B11 = [[2, 0.5], [0.5, 1]], F̄ = [1, 1],
/// gains ch0 (WM 4, α 2), ch1 (WM 10, α 2).
/// ch0: H = 1 + 0.5·2·10 = 11, d1 = d2 = 2: 3αd1 − d2 = 10, 4H/10 = 4.4 > WM = 4 ✗.
/// ch1: H = 1 + 0.5·2·4 = 5, d1 = d2 = 1: 3·2·1 − 1 = 5, 4·5/5 = 4, H/d1 = 5; WM = 10 ✓.
#[test]
fn per_channel_hand_case() {
    let b = B11Bounds::from_matrix(2, &[2.0, 0.5, 0.5, 1.0]).unwrap();
    let r = check_per_channel(&[p(4.0, 2.0), p(10.0, 2.0)], &[1.0, 1.0], &b).unwrap();
    assert!(!r.certified());
    assert!(!r.channel_certified(0));
    assert!(r.channel_certified(1));
    assert_eq!(r.certified_mask(2), 0b10);
    let c = cond(&r, Some(0), "WM > 4H/(3α·d1 − d2)");
    assert!((c.required - 4.4).abs() < 1e-12);
    let c = cond(&r, Some(1), "WM > H/d1");
    assert!((c.required - 5.0).abs() < 1e-12);
}

/// Observer hand case: B11 = [[1, 0.8], [0.8, 1]] (not dominant, g1 = 0.2 but coupled).
/// Paper's rule: p ≥ 0.8. Dominant rule with WM = [1, 4], margin 0:
/// p0 = 0.8·4/1 − 1 = 2.2, p1 = 0.8·1/4 − 1 < 0 → 0.
#[test]
fn observer_p_rules_hand_case() {
    let b = B11Bounds::from_matrix(2, &[1.0, 0.8, 0.8, 1.0]).unwrap();
    assert!((observer_p_paper(&b) - 0.8).abs() < 1e-15);
    let pd = observer_p_dominant(&b, &[1.0, 4.0], 0.0).unwrap();
    assert!((pd[0] - 2.2).abs() < 1e-12 && pd[1] == 0.0, "{pd:?}");
    let pd = observer_p_dominant(&b, &[1.0, 4.0], 0.5).unwrap();
    assert!((pd[0] - (1.5 * 3.2 - 1.0)).abs() < 1e-12);
    assert!(observer_p_dominant(&b, &[1.0], 0.0).is_err());
    assert!(observer_p_dominant(&b, &[1.0, 0.0], 0.0).is_err());
}

/// Observer check: P + B11 and F̄ + Γ. B11 = [[1, 0.8], [0.8, 1]], p = [3, 3],
/// Γ = [1, 1], F̄ = [1, 1], WM = [20, 20], α = 2.
/// ch0: d1 = d2 = 4, H = (1 + 1) + 0.8·2·20 = 34, 3αd1 − d2 = 20, 4H/20 = 6.8,
/// H/d1 = 8.5; WM = 20 ✓.
#[test]
fn observer_check_hand_case() {
    let b = B11Bounds::from_matrix(2, &[1.0, 0.8, 0.8, 1.0]).unwrap();
    let op = ObserverParams {
        alg: p(20.0, 2.0),
        p: 3.0,
        gamma: 1.0,
        cz: 5.0,
    };
    let r = check_observer(&[op, op], &[1.0, 1.0], &b).unwrap();
    assert!(r.certified(), "{r}");
    let c = cond(&r, Some(0), "WM > H/d1");
    assert!((c.required - 8.5).abs() < 1e-12);
    let c = cond(&r, Some(0), "WM > 4H/(3α·d1 − d2)");
    assert!((c.required - 6.8).abs() < 1e-12);
    // without Γ in F̄ the required H/d1 would be 8.25: check Γ is included
    assert!(r.notes.iter().any(|n| n.contains("= 2.0000 + 32.0000")), "{:?}", r.notes);
}

#[test]
fn relative_uncertainty_and_samples() {
    let b = B11Bounds::from_samples(2, [&[2.0, 0.1, 0.1, 1.0][..], &[3.0, -0.3, 0.2, 0.5][..]])
        .unwrap();
    assert_eq!((b.diag_min(0), b.diag_max(0), b.diag_min(1), b.diag_max(1)), (2.0, 3.0, 0.5, 1.0));
    assert_eq!((b.off_abs(0, 1), b.off_abs(1, 0)), (0.3, 0.2));
    let w = b.with_relative_uncertainty(0.1);
    assert!((w.diag_min(0) - 1.8).abs() < 1e-15 && (w.diag_max(0) - 3.3).abs() < 1e-15);
    assert!(B11Bounds::from_matrix(2, &[1.0; 3]).is_err());
    assert!(B11Bounds::from_matrix(9, &[1.0; 81]).is_err());
    assert!(B11Bounds::from_matrix(1, &[f64::NAN]).is_err());
}

/// Super-twisting hand case: C = 1, Γm = 1, ΓM = 2, k2 = 3:
/// k1² ≥ 4·1·2·(3 + 1)/(1·(3 − 1)) = 16 → k1 ≥ 4.
#[test]
fn super_twisting_hand_case() {
    let ok = check_super_twisting(&SuperTwistingParams::new(4.0, 3.0), 1.0, 1.0, 2.0);
    assert!(ok.certified(), "{ok}");
    let bad = check_super_twisting(&SuperTwistingParams::new(3.9, 3.0), 1.0, 1.0, 2.0);
    assert!(!bad.certified());
    let bad = check_super_twisting(&SuperTwistingParams::new(100.0, 0.5), 1.0, 1.0, 2.0);
    assert!(!bad.certified());
    let fo = check_first_order(2.1, &Alg1Bounds { h: 1.0, d1: 0.5, d2: 1.0 });
    assert!(fo.certified());
    assert!(!check_first_order(1.9, &Alg1Bounds { h: 1.0, d1: 0.5, d2: 1.0 }).certified());
}

#[test]
fn reaching_bound_hand_case() {
    // H = 0, d = 1, α = 2, β = 1/2, WM = 1: a1 = 1, a2 = 2; r = 1/2;
    // q = |0.5 − 0.5·0.5| = 0.25. K = sqrt(1)·(1 + 1/2) = 1.5.
    // From z1M = 1: T ≤ 1.5/(1 − 0.5) = 3.
    let b = Alg1Bounds { h: 0.0, d1: 1.0, d2: 1.0 };
    let pp = p(1.0, 2.0);
    assert!((contraction_factor(&pp, &b).unwrap() - 0.25).abs() < 1e-15);
    assert!((reaching_time_from_extremum(&pp, &b, 1.0).unwrap() - 3.0).abs() < 1e-12);
    let (t0, m1, _) = reaching_time_bound(&pp, &b, 1.0, 0.0).unwrap();
    // moving away branch with z2 = 0: t0 = 0, m1 = 1
    assert_eq!((t0, m1), (0.0, 1.0));
}
