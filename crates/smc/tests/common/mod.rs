//! Plant simulators for the integration tests: fine-step exact integration of the
//! perturbed double integrator (paper §2) and of a relative-degree-one plant, with the
//! control sampled at T and held (zero-order hold).
#![allow(dead_code)]

/// Perturbed double integrator `z1' = z2, z2' = h + d·w` (paper §2). h and d are given
/// as functions of (t, z1, z2, w); the acceleration is held over each substep δ and the
/// state advanced exactly (parabola), so the only approximation is the substep hold of
/// h and d.
pub struct DoubleIntegrator {
    pub z1: f64,
    pub z2: f64,
    pub t: f64,
}

/// What a run records.
#[derive(Debug, Default, Clone)]
pub struct Trace {
    /// (t, z1) at every continuous-time extremum (z2 changes sign between substeps).
    pub extrema: Vec<(f64, f64)>,
    /// (t, z1, z2) at every control sample.
    pub samples: Vec<(f64, f64, f64)>,
}

impl DoubleIntegrator {
    /// Runs `n_samples` control periods of length `t_s`, each split into `n_sub` substeps.
    /// `control(z1_k) -> w`, `dist(t, z1, z2, w) -> (h, d)`.
    pub fn run(
        &mut self,
        n_samples: usize,
        t_s: f64,
        n_sub: usize,
        mut control: impl FnMut(f64) -> f64,
        mut dist: impl FnMut(f64, f64, f64, f64) -> (f64, f64),
    ) -> Trace {
        let dt = t_s / n_sub as f64;
        let mut tr = Trace::default();
        for _ in 0..n_samples {
            tr.samples.push((self.t, self.z1, self.z2));
            let w = control(self.z1);
            for _ in 0..n_sub {
                let (h, d) = dist(self.t, self.z1, self.z2, w);
                let a = h + d * w;
                let z2_new = self.z2 + a * dt;
                if self.z2 != 0.0 && (z2_new == 0.0 || z2_new.signum() != self.z2.signum()) {
                    // exact extremum inside the substep: z2 = 0 at τ = −z2/a
                    let tau = -self.z2 / a;
                    let z1_ext = self.z1 + self.z2 * tau + 0.5 * a * tau * tau;
                    tr.extrema.push((self.t + tau, z1_ext));
                }
                self.z1 += self.z2 * dt + 0.5 * a * dt * dt;
                self.z2 = z2_new;
                self.t += dt;
            }
        }
        tr
    }
}

/// Relative-degree-one plant `s' = h + d·u`, exact per substep with u held over T.
pub fn run_first_order_plant(
    s0: f64,
    n_samples: usize,
    t_s: f64,
    n_sub: usize,
    mut control: impl FnMut(f64) -> f64,
    mut dist: impl FnMut(f64, f64) -> (f64, f64),
) -> Vec<(f64, f64)> {
    let dt = t_s / n_sub as f64;
    let (mut s, mut t) = (s0, 0.0);
    let mut out = Vec::with_capacity(n_samples);
    for _ in 0..n_samples {
        out.push((t, s));
        let u = control(s);
        for _ in 0..n_sub {
            let (h, d) = dist(t, s);
            s += (h + d * u) * dt;
            t += dt;
        }
    }
    out
}

/// Smooth random disturbance with |h| ≤ frac·H: a sum of two sinusoids.
#[derive(Debug, Clone, Copy)]
pub struct Smooth {
    pub amp: [f64; 2],
    pub om: [f64; 2],
    pub ph: [f64; 2],
}

impl Smooth {
    pub fn eval(&self, t: f64) -> f64 {
        let n = self.amp[0].abs() + self.amp[1].abs();
        if n == 0.0 {
            return 0.0;
        }
        (self.amp[0] * (self.om[0] * t + self.ph[0]).sin()
            + self.amp[1] * (self.om[1] * t + self.ph[1]).sin())
            / n
    }
}

/// sup |x| over samples with t ≥ t0.
pub fn sup_after(samples: &[(f64, f64, f64)], t0: f64) -> (f64, f64) {
    samples
        .iter()
        .filter(|s| s.0 >= t0)
        .fold((0.0_f64, 0.0_f64), |(a, b), s| (a.max(s.1.abs()), b.max(s.2.abs())))
}

/// The first time after which every sample satisfies |z1| ≤ e1 and |z2| ≤ e2 (None if the
/// last sample does not).
pub fn entry_time(samples: &[(f64, f64, f64)], e1: f64, e2: f64) -> Option<f64> {
    let mut t_in = None;
    for s in samples {
        if s.1.abs() <= e1 && s.2.abs() <= e2 {
            if t_in.is_none() {
                t_in = Some(s.0);
            }
        } else {
            t_in = None;
        }
    }
    t_in
}
