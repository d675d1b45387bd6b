//! The baselines: the first-order reaching condition and Levant's super-twisting
//! condition.
use super::*;

/// First-order reaching condition for `s' = h + d·u`, `|h| < H`, `d ≥ d1`: `K > H/d1`.
pub fn check_first_order(k: f64, bounds: &Alg1Bounds) -> GainReport {
    use ConditionKind::*;
    let mut r = GainReport::new("First-order sliding mode reaching condition");
    r.push(Condition::new(None, Certificate, "d1 > 0 (declared bound)", "bounds", bounds.d1, 0.0, true));
    r.push(Condition::new(None, Certificate, "K > H/d1", "η-reaching", k, bounds.h / bounds.d1, true));
    r
}

/// Levant's sufficient condition for super-twisting on `s' = φ + γ·u` with `|φ'| ≤ C`,
/// `Γm ≤ γ ≤ ΓM`: `k2 > C/Γm`, `k1² ≥ 4·C·ΓM·(k2 + C) / (Γm²·(Γm·k2 − C))`.
pub fn check_super_twisting(p: &SuperTwistingParams, c: f64, gm: f64, gmax: f64) -> GainReport {
    use ConditionKind::*;
    let mut r = GainReport::new("Super-twisting gain conditions (Levant)");
    r.push(Condition::new(None, Certificate, "Γm > 0 (declared bound)", "bounds", gm, 0.0, true));
    r.push(Condition::new(None, Certificate, "ΓM >= Γm (declared bounds)", "bounds", gmax, gm, false));
    r.push(Condition::new(None, Certificate, "C >= 0 (declared bound)", "bounds", c, 0.0, false));
    r.push(Condition::new(None, Certificate, "k2 > C/Γm", "Levant", p.k2, c / gm, true));
    let den = gm * gm * (gm * p.k2 - c);
    let req = if den > 0.0 {
        4.0 * c * gmax * (p.k2 + c) / den
    } else {
        f64::INFINITY
    };
    r.push(Condition::new(
        None,
        Certificate,
        "k1² >= 4CΓM(k2+C)/(Γm²(Γm k2 − C))",
        "Levant",
        p.k1 * p.k1,
        req,
        false,
    ));
    r
}
