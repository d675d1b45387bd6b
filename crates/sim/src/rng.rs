//! Small seeded pseudo-random number generator for sensor noise (no dependencies).
//!
//! `xoshiro256**` (Blackman & Vigna, 2018) seeded through `splitmix64`, and standard
//! normal deviates by the Box–Muller transform (both deviates of a pair are used).
//! Deterministic: the same seed gives the same stream on every platform (only integer
//! arithmetic plus `ln`, `sqrt`, `sin_cos` of IEEE doubles).

/// `xoshiro256**` generator with a cached second Box–Muller deviate.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
    spare: Option<f64>,
}

#[inline]
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// Seed the four state words from `seed` with splitmix64 (never all zero).
    pub fn new(seed: u64) -> Self {
        let mut sm = seed;
        let mut s = [0u64; 4];
        for w in &mut s {
            *w = splitmix64(&mut sm);
        }
        if s == [0; 4] {
            s[0] = 1;
        }
        Rng { s, spare: None }
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform deviate in the open interval (0, 1) (53 random bits, never 0).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate N(0, 1) (Box–Muller).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let u1 = self.uniform();
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// `std · N(0,1)`; returns exactly 0 without consuming the stream when `std == 0`,
    /// so that switching one noise source off does not shift the others.
    #[inline]
    pub fn gauss(&mut self, std: f64) -> f64 {
        if std == 0.0 {
            0.0
        } else {
            std * self.normal()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xoshiro_reference_vector() {
        // Reference: the C implementation (prng.di.unimi.it/xoshiro256starstar.c)
        // with state {1, 2, 3, 4} yields 11520, 0, 1509978240, 1215971899390074240.
        let mut r = Rng { s: [1, 2, 3, 4], spare: None };
        assert_eq!(r.next_u64(), 11520);
        assert_eq!(r.next_u64(), 0);
        assert_eq!(r.next_u64(), 1509978240);
        assert_eq!(r.next_u64(), 1215971899390074240);
    }

    #[test]
    fn splitmix_reference() {
        // splitmix64 with seed 0: first output 0xE220A8397B1DCDAF (Vigna's reference).
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn deterministic_and_seed_dependent() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        let mut c = Rng::new(43);
        let va: Vec<f64> = (0..100).map(|_| a.normal()).collect();
        let vb: Vec<f64> = (0..100).map(|_| b.normal()).collect();
        let vc: Vec<f64> = (0..100).map(|_| c.normal()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn normal_moments() {
        let mut r = Rng::new(7);
        let n = 200_000;
        let (mut m1, mut m2, mut m4) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            m1 += z;
            m2 += z * z;
            m4 += z * z * z * z;
        }
        let n = n as f64;
        let (m1, m2, m4) = (m1 / n, m2 / n, m4 / n);
        // standard errors: mean 1/sqrt(n) = 2.2e-3, var sqrt(2/n) = 3.2e-3, kurtosis ~ 0.02
        assert!(m1.abs() < 0.012, "mean {m1}");
        assert!((m2 - 1.0).abs() < 0.016, "variance {m2}");
        assert!((m4 - 3.0).abs() < 0.1, "fourth moment {m4}");
    }

    #[test]
    fn uniform_in_open_interval_and_mean() {
        let mut r = Rng::new(1);
        let mut s = 0.0;
        for _ in 0..100_000 {
            let u = r.uniform();
            assert!(u > 0.0 && u < 1.0);
            s += u;
        }
        assert!((s / 100_000.0 - 0.5).abs() < 0.005);
    }

    #[test]
    fn zero_std_consumes_nothing() {
        let mut a = Rng::new(5);
        let mut b = Rng::new(5);
        assert_eq!(a.gauss(0.0), 0.0);
        assert_eq!(a.normal(), b.normal());
    }
}
