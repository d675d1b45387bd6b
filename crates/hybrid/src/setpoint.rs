//! Setpoints and their time laws.
//!
//! The paper regulates q1d = 0 (§4: s1 = q1' + c·q1). Here e1 = q1 − q1d(t) and
//! e1' = q1' − q1d'(t), so s1 = e1' + c·e1 tracks a reference whose derivative is known
//! analytically (quintic ramps, a circle or a polyline on the plane at constant force).
//! A [`Setpoint`] is `Copy` with fixed-capacity arrays so that it can cross a single-slot
//! mailbox without allocation.
use arm::MAX_DOF;

/// Maximum number of vertices of a polyline target.
pub const MAX_POLY: usize = 16;

/// What the position loop should track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Target {
    /// q1d in joint space, in the order of q with q2 removed (n − 1 entries used).
    Joint { q1d: [f64; MAX_DOF] },
    /// A tool point on the plane: (x, y) in the world frame (m) and the tool pitch (rad,
    /// angle of the tool x axis below the plane, positive pointing into the plane).
    /// Solved by inverse kinematics when the setpoint changes (needs the model then).
    Tool { x: f64, y: f64, pitch: f64 },
    /// A circle on the plane at constant force: centre (cx, cy), radius (m), one turn per
    /// `period_s`, starting at `start_angle` (rad, from +x), constant pitch.
    Circle { cx: f64, cy: f64, radius: f64, period_s: f64, start_angle: f64, pitch: f64 },
    /// A polyline on the plane at constant force, visited rest-to-rest vertex to vertex
    /// (continuous reference velocity at corners), mean speed `speed` (m/s).
    Polyline { points: [[f64; 2]; MAX_POLY], len: usize, speed: f64, pitch: f64 },
}

/// The reference: normal force λd (N, > 0 pressing), a position target and a ramp time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Setpoint {
    /// Desired normal force λd (N).
    pub lambda_d: f64,
    pub target: Target,
    /// Time (s) of the quintic ramp from the current reference to the new one (and the
    /// acceleration time of a circle). 0 = step.
    pub ramp_time: f64,
}

impl Setpoint {
    /// A joint-space setpoint from a slice (q1 order).
    pub fn joint(lambda_d: f64, q1d: &[f64], ramp_time: f64) -> Setpoint {
        let mut a = [0.0; MAX_DOF];
        for (d, s) in a.iter_mut().zip(q1d) {
            *d = *s;
        }
        Setpoint { lambda_d, target: Target::Joint { q1d: a }, ramp_time }
    }

    /// A polyline setpoint from a slice of vertices (at most MAX_POLY are used).
    pub fn polyline(lambda_d: f64, pts: &[[f64; 2]], speed: f64, pitch: f64, ramp_time: f64) -> Setpoint {
        let mut points = [[0.0; 2]; MAX_POLY];
        let len = pts.len().min(MAX_POLY);
        points[..len].copy_from_slice(&pts[..len]);
        Setpoint { lambda_d, target: Target::Polyline { points, len, speed, pitch }, ramp_time }
    }

    /// All numbers finite and in range.
    pub fn is_valid(&self) -> bool {
        let f = |x: f64| x.is_finite();
        if !(f(self.lambda_d) && self.lambda_d >= 0.0 && f(self.ramp_time) && self.ramp_time >= 0.0) {
            return false;
        }
        match &self.target {
            Target::Joint { q1d } => q1d.iter().all(|x| f(*x)),
            Target::Tool { x, y, pitch } => f(*x) && f(*y) && f(*pitch),
            Target::Circle { cx, cy, radius, period_s, start_angle, pitch } => {
                f(*cx) && f(*cy) && f(*radius) && *radius > 0.0 && f(*period_s) && *period_s > 0.0 && f(*start_angle) && f(*pitch)
            }
            Target::Polyline { points, len, speed, pitch } => {
                *len >= 1 && *len <= MAX_POLY && points[..*len].iter().all(|p| f(p[0]) && f(p[1])) && f(*speed) && *speed > 0.0 && f(*pitch)
            }
        }
    }
}

/// Quintic rest-to-rest blend: returns (σ, σ', σ'') for u = (t − t0)/T clamped to [0, 1],
/// σ = 10u³ − 15u⁴ + 6u⁵ (zero velocity and acceleration at both ends). `dur` = T.
pub fn quintic(t: f64, t0: f64, dur: f64) -> (f64, f64, f64) {
    if dur <= 0.0 {
        return if t >= t0 { (1.0, 0.0, 0.0) } else { (0.0, 0.0, 0.0) };
    }
    let u = ((t - t0) / dur).clamp(0.0, 1.0);
    if u <= 0.0 || u >= 1.0 {
        return (if u >= 1.0 { 1.0 } else { 0.0 }, 0.0, 0.0);
    }
    let u2 = u * u;
    let u3 = u2 * u;
    let s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
    let ds = 30.0 * u2 * (1.0 - u) * (1.0 - u) / dur;
    let dds = 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2) / (dur * dur);
    (s, ds, dds)
}

/// Phase law of a circle that accelerates smoothly: θ'(τ) = ω·σ(τ/Ta) (σ quintic) for
/// τ < Ta, then ω. Returns (θ − θ0, θ'). θ = ω·Ta·(2.5u⁴ − 3u⁵ + u⁶) for u = τ/Ta < 1.
pub fn circle_phase(tau: f64, omega: f64, ta: f64) -> (f64, f64) {
    if tau <= 0.0 {
        return (0.0, 0.0);
    }
    if ta <= 0.0 || tau >= ta {
        let th0 = if ta > 0.0 { omega * ta * 0.5 } else { 0.0 };
        let t_rest = if ta > 0.0 { tau - ta } else { tau };
        return (th0 + omega * t_rest, omega);
    }
    let u = tau / ta;
    let u4 = u * u * u * u;
    let th = omega * ta * u4 * (2.5 - 3.0 * u + u * u);
    let (s, _, _) = quintic(tau, 0.0, ta);
    (th, omega * s)
}

/// Cubic Hermite interpolation on [0, 1] between (p0, m0) and (p1, m1) (m = dp/du):
/// returns (p(u), dp/du(u)).
#[inline]
pub fn hermite(u: f64, p0: f64, m0: f64, p1: f64, m1: f64) -> (f64, f64) {
    let u2 = u * u;
    let u3 = u2 * u;
    let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
    let h10 = u3 - 2.0 * u2 + u;
    let h01 = -2.0 * u3 + 3.0 * u2;
    let h11 = u3 - u2;
    let p = h00 * p0 + h10 * m0 + h01 * p1 + h11 * m1;
    let d00 = 6.0 * u2 - 6.0 * u;
    let d10 = 3.0 * u2 - 4.0 * u + 1.0;
    let d01 = -6.0 * u2 + 6.0 * u;
    let d11 = 3.0 * u2 - 2.0 * u;
    (p, d00 * p0 + d10 * m0 + d01 * p1 + d11 * m1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fd(f: impl Fn(f64) -> f64, t: f64) -> f64 {
        let h = 1e-6;
        (f(t + h) - f(t - h)) / (2.0 * h)
    }

    proptest! {
        #[test]
        fn quintic_derivatives_match_finite_differences(u in 0.01f64..0.99, dur in 0.1f64..5.0, t0 in -1.0f64..1.0) {
            let t = t0 + u * dur;
            let (_, ds, dds) = quintic(t, t0, dur);
            prop_assert!((ds - fd(|t| quintic(t, t0, dur).0, t)).abs() < 1e-6 * (1.0 + ds.abs()));
            prop_assert!((dds - fd(|t| quintic(t, t0, dur).1, t)).abs() < 1e-5 * (1.0 + dds.abs()));
        }

        #[test]
        fn circle_phase_derivative(tau in 0.01f64..4.0, omega in 0.1f64..5.0, ta in 0.0f64..2.0) {
            prop_assume!((tau - ta).abs() > 1e-3);
            let (_, w) = circle_phase(tau, omega, ta);
            prop_assert!((w - fd(|t| circle_phase(t, omega, ta).0, tau)).abs() < 1e-6 * (1.0 + w.abs()));
        }

        #[test]
        fn hermite_reproduces_cubics(a in -2.0f64..2.0, b in -2.0f64..2.0, c in -2.0f64..2.0, d in -2.0f64..2.0, u in 0.0f64..1.0) {
            // any cubic is reproduced exactly by Hermite interpolation of its end values and slopes
            let p = |x: f64| a + b * x + c * x * x + d * x * x * x;
            let dp = |x: f64| b + 2.0 * c * x + 3.0 * d * x * x;
            let (v, dv) = hermite(u, p(0.0), dp(0.0), p(1.0), dp(1.0));
            prop_assert!((v - p(u)).abs() < 1e-12);
            prop_assert!((dv - dp(u)).abs() < 1e-12);
        }
    }

    #[test]
    fn quintic_endpoints() {
        assert_eq!(quintic(-1.0, 0.0, 1.0), (0.0, 0.0, 0.0));
        assert_eq!(quintic(2.0, 0.0, 1.0), (1.0, 0.0, 0.0));
        assert!((quintic(0.5, 0.0, 1.0).0 - 0.5).abs() < 1e-15);
        assert_eq!(quintic(0.0, 0.0, 0.0), (1.0, 0.0, 0.0));
        // continuity of the circle phase at the end of acceleration
        let (a, wa) = circle_phase(1.0 - 1e-9, 2.0, 1.0);
        let (b, wb) = circle_phase(1.0 + 1e-9, 2.0, 1.0);
        assert!((a - b).abs() < 1e-8 && (wa - wb).abs() < 1e-6);
    }

    #[test]
    fn setpoint_validation() {
        assert!(Setpoint::joint(10.0, &[0.1, 0.2, 0.3], 0.5).is_valid());
        assert!(!Setpoint::joint(f64::NAN, &[0.1], 0.5).is_valid());
        assert!(!Setpoint::joint(10.0, &[f64::INFINITY], 0.5).is_valid());
        assert!(!Setpoint::polyline(10.0, &[], 0.1, 0.0, 0.5).is_valid());
        assert!(Setpoint::polyline(10.0, &[[0.5, 0.0], [0.6, 0.1]], 0.1, 0.0, 0.5).is_valid());
    }
}
