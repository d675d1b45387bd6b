//! Explicit Runge–Kutta steppers on caller-owned, preallocated buffers.
//!
//! The derivative of the first stage `k1 = f(x0)` is supplied by the caller: the
//! simulator keeps the model terms evaluated at the end of the previous step and only
//! re-solves them with the new (zero-order-hold) torque, so a classical RK4 step costs
//! three model evaluations plus one at the end point (which is the next step's `k1` and
//! gives λ, residuals and energy at the reported state).
//!
//! * [`Rk4`]: classical 4th-order Runge–Kutta.
//! * [`Dopri5`]: Dormand–Prince 5(4) with the FSAL property (`k7 = f(x1)`) and an
//!   embedded 4th-order error estimate (Dormand & Prince 1980; Hairer, Nørsett, Wanner,
//!   *Solving ODEs I*, §II.5, Table 5.2).

/// Classical RK4: `x1 = x0 + h/6 (k1 + 2 k2 + 2 k3 + k4)`.
#[derive(Clone, Debug)]
pub struct Rk4 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    pub fn new(dim: usize) -> Self {
        Rk4 { k2: vec![0.0; dim], k3: vec![0.0; dim], k4: vec![0.0; dim], tmp: vec![0.0; dim] }
    }

    /// One step of size `h` from `x0` (with `k1 = f(x0)` given) into `x1`.
    /// `f` is not evaluated at `x1`.
    pub fn step<E, F>(&mut self, x0: &[f64], k1: &[f64], h: f64, f: &mut F, x1: &mut [f64]) -> Result<(), E>
    where
        F: FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    {
        let n = x0.len();
        for i in 0..n {
            self.tmp[i] = x0[i] + 0.5 * h * k1[i];
        }
        f(&self.tmp, &mut self.k2)?;
        for i in 0..n {
            self.tmp[i] = x0[i] + 0.5 * h * self.k2[i];
        }
        f(&self.tmp, &mut self.k3)?;
        for i in 0..n {
            self.tmp[i] = x0[i] + h * self.k3[i];
        }
        f(&self.tmp, &mut self.k4)?;
        let h6 = h / 6.0;
        for i in 0..n {
            x1[i] = x0[i] + h6 * (k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        Ok(())
    }
}

// Dormand–Prince 5(4) tableau.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// error coefficients b - b̂
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Dormand–Prince 5(4) stepper (FSAL).
#[derive(Clone, Debug)]
pub struct Dopri5 {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    tmp: Vec<f64>,
}

impl Dopri5 {
    pub fn new(dim: usize) -> Self {
        let z = || vec![0.0; dim];
        Dopri5 { k2: z(), k3: z(), k4: z(), k5: z(), k6: z(), tmp: z() }
    }

    /// One trial step of size `h`: 5th-order solution in `x1`, `k7 = f(x1)`, and the
    /// returned error norm `sqrt(mean((e_i / (atol + rtol·max(|x0_i|, |x1_i|)))²))`
    /// (accept when ≤ 1). The last evaluation of `f` is at `x1`.
    #[allow(clippy::too_many_arguments)]
    pub fn try_step<E, F>(
        &mut self,
        x0: &[f64],
        k1: &[f64],
        h: f64,
        rtol: f64,
        atol: f64,
        f: &mut F,
        x1: &mut [f64],
        k7: &mut [f64],
    ) -> Result<f64, E>
    where
        F: FnMut(&[f64], &mut [f64]) -> Result<(), E>,
    {
        let _ = (C2, C3, C4, C5); // nodes, documented; the system is autonomous within a step
        let n = x0.len();
        for i in 0..n {
            self.tmp[i] = x0[i] + h * A21 * k1[i];
        }
        f(&self.tmp, &mut self.k2)?;
        for i in 0..n {
            self.tmp[i] = x0[i] + h * (A31 * k1[i] + A32 * self.k2[i]);
        }
        f(&self.tmp, &mut self.k3)?;
        for i in 0..n {
            self.tmp[i] = x0[i] + h * (A41 * k1[i] + A42 * self.k2[i] + A43 * self.k3[i]);
        }
        f(&self.tmp, &mut self.k4)?;
        for i in 0..n {
            self.tmp[i] = x0[i] + h * (A51 * k1[i] + A52 * self.k2[i] + A53 * self.k3[i] + A54 * self.k4[i]);
        }
        f(&self.tmp, &mut self.k5)?;
        for i in 0..n {
            self.tmp[i] = x0[i]
                + h * (A61 * k1[i] + A62 * self.k2[i] + A63 * self.k3[i] + A64 * self.k4[i] + A65 * self.k5[i]);
        }
        f(&self.tmp, &mut self.k6)?;
        for i in 0..n {
            x1[i] = x0[i] + h * (B1 * k1[i] + B3 * self.k3[i] + B4 * self.k4[i] + B5 * self.k5[i] + B6 * self.k6[i]);
        }
        f(x1, k7)?;
        let mut acc = 0.0;
        for i in 0..n {
            let e = h
                * (E1 * k1[i] + E3 * self.k3[i] + E4 * self.k4[i] + E5 * self.k5[i] + E6 * self.k6[i] + E7 * k7[i]);
            let sc = atol + rtol * x0[i].abs().max(x1[i].abs());
            acc += (e / sc) * (e / sc);
        }
        Ok((acc / n.max(1) as f64).sqrt())
    }
}

/// Step-size update factor for a 5(4) pair: `0.9 · err^(-1/5)`, clamped to [0.2, 5].
#[inline]
pub fn dopri_factor(err: f64) -> f64 {
    if err <= 0.0 || !err.is_finite() {
        return if err.is_finite() { 5.0 } else { 0.2 };
    }
    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    // x'' = -x  (x = [x, v]); exact: x = cos t
    fn osc(x: &[f64], dx: &mut [f64]) -> Result<(), ()> {
        dx[0] = x[1];
        dx[1] = -x[0];
        Ok(())
    }

    fn rk4_err(h: f64) -> f64 {
        let mut s = Rk4::new(2);
        let mut x = [1.0, 0.0];
        let mut k1 = [0.0; 2];
        let mut x1 = [0.0; 2];
        let steps = (1.0 / h).round() as usize;
        for _ in 0..steps {
            osc(&x, &mut k1).unwrap();
            s.step(&x, &k1, h, &mut osc, &mut x1).unwrap();
            x = x1;
        }
        (x[0] - 1f64.cos()).abs().max((x[1] + 1f64.sin()).abs())
    }

    #[test]
    fn rk4_is_fourth_order() {
        let e1 = rk4_err(0.02);
        let e2 = rk4_err(0.01);
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}");
        assert!(e2 < 1e-9);
    }

    fn dopri_fixed_err(h: f64) -> f64 {
        let mut s = Dopri5::new(2);
        let mut x = [1.0, 0.0];
        let mut k1 = [0.0; 2];
        osc(&x, &mut k1).unwrap();
        let mut x1 = [0.0; 2];
        let mut k7 = [0.0; 2];
        let steps = (1.0 / h).round() as usize;
        for _ in 0..steps {
            s.try_step(&x, &k1, h, 1e-6, 1e-6, &mut osc, &mut x1, &mut k7).unwrap();
            x = x1;
            k1 = k7;
        }
        (x[0] - 1f64.cos()).abs().max((x[1] + 1f64.sin()).abs())
    }

    #[test]
    fn dopri_is_fifth_order() {
        let e1 = dopri_fixed_err(0.1);
        let e2 = dopri_fixed_err(0.05);
        let order = (e1 / e2).log2();
        assert!((order - 5.0).abs() < 0.3, "observed order {order}");
    }

    #[test]
    fn dopri_error_estimate_is_fourth_order_local() {
        // local error estimate scales like h^5
        let mut s = Dopri5::new(2);
        let x = [1.0, 0.0];
        let mut k1 = [0.0; 2];
        osc(&x, &mut k1).unwrap();
        let mut x1 = [0.0; 2];
        let mut k7 = [0.0; 2];
        let e1 = s.try_step(&x, &k1, 0.2, 0.0, 1.0, &mut osc, &mut x1, &mut k7).unwrap();
        let e2 = s.try_step(&x, &k1, 0.1, 0.0, 1.0, &mut osc, &mut x1, &mut k7).unwrap();
        let order = (e1 / e2).log2();
        assert!((order - 5.0).abs() < 0.3, "observed local order {order}");
        // FSAL: k7 = f(x1)
        let mut d = [0.0; 2];
        osc(&x1, &mut d).unwrap();
        assert_eq!(d, k7);
    }

    #[test]
    fn factor_clamps() {
        assert_eq!(dopri_factor(0.0), 5.0);
        assert_eq!(dopri_factor(f64::NAN), 0.2);
        assert!((dopri_factor(1.0) - 0.9).abs() < 1e-15);
    }
}
