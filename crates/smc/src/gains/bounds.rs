//! Declared bounds: of one Algorithm 1 channel (|h| < H, d1 < d < d2) and of the
//! matrix B11 of eq. (6), element-wise.
use super::*;

/// Declared bounds of one Algorithm 1 channel (paper §2): `|h| < H`, `0 < d1 < d < d2`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Alg1Bounds {
    /// H: bound on the drift |h|.
    pub h: f64,
    /// d1: lower bound of the control gain d.
    pub d1: f64,
    /// d2: upper bound of the control gain d.
    pub d2: f64,
}

/// Element-wise bounds of the (uncertain) matrix B11 of eq. (6), n ≤ [`MAX_CHANNELS`]:
/// `diag_min_i ≤ B11ii ≤ diag_max_i`, `|B11ij| ≤ off_abs_ij` (i ≠ j).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct B11Bounds {
    n: usize,
    diag_min: [f64; MAX_CHANNELS],
    diag_max: [f64; MAX_CHANNELS],
    off_abs: [[f64; MAX_CHANNELS]; MAX_CHANNELS],
}

impl B11Bounds {
    pub(crate) fn empty(n: usize) -> Result<Self, SmcError> {
        if n == 0 || n > MAX_CHANNELS {
            return Err(SmcError::ChannelCount(n));
        }
        Ok(B11Bounds {
            n,
            diag_min: [f64::INFINITY; MAX_CHANNELS],
            diag_max: [f64::NEG_INFINITY; MAX_CHANNELS],
            off_abs: [[0.0; MAX_CHANNELS]; MAX_CHANNELS],
        })
    }

    /// A known matrix (row-major, n×n): the bounds are the matrix itself.
    pub fn from_matrix(n: usize, b: &[f64]) -> Result<Self, SmcError> {
        let mut s = Self::empty(n)?;
        s.include(b)?;
        Ok(s)
    }

    /// The envelope of a set of sampled matrices (row-major n×n each), e.g. B11 = M*⁻¹
    /// evaluated over a grid of the workspace. (Only as good as the sampling.)
    pub fn from_samples<'a>(
        n: usize,
        samples: impl IntoIterator<Item = &'a [f64]>,
    ) -> Result<Self, SmcError> {
        let mut s = Self::empty(n)?;
        let mut any = false;
        for b in samples {
            s.include(b)?;
            any = true;
        }
        if !any {
            return Err(SmcError::LengthMismatch {
                what: "samples",
                got: 0,
                expected: 1,
            });
        }
        Ok(s)
    }

    pub(crate) fn include(&mut self, b: &[f64]) -> Result<(), SmcError> {
        let n = self.n;
        if b.len() != n * n {
            return Err(SmcError::LengthMismatch {
                what: "B11 (row-major n×n)",
                got: b.len(),
                expected: n * n,
            });
        }
        for i in 0..n {
            for j in 0..n {
                let x = b[i * n + j];
                if !x.is_finite() {
                    return Err(SmcError::InvalidParameter {
                        name: "B11 entry",
                        value: x,
                        why: "must be finite",
                    });
                }
                if i == j {
                    self.diag_min[i] = self.diag_min[i].min(x);
                    self.diag_max[i] = self.diag_max[i].max(x);
                } else {
                    self.off_abs[i][j] = self.off_abs[i][j].max(x.abs());
                }
            }
        }
        Ok(())
    }

    /// Widens by a relative uncertainty `rel` ≥ 0: diagonal in
    /// `[min·(1−rel), max·(1+rel)]`, off-diagonal bounds ·(1+rel).
    pub fn with_relative_uncertainty(mut self, rel: f64) -> Self {
        let rel = if rel.is_finite() && rel > 0.0 { rel } else { 0.0 };
        for i in 0..self.n {
            self.diag_min[i] *= 1.0 - rel;
            self.diag_max[i] *= 1.0 + rel;
            for j in 0..self.n {
                self.off_abs[i][j] *= 1.0 + rel;
            }
        }
        self
    }

    /// `P + B11` with `P = diag(p)` (the matrix of the observer error, eq. 12).
    pub fn shifted(&self, p: &[f64]) -> Result<Self, SmcError> {
        if p.len() != self.n {
            return Err(SmcError::LengthMismatch {
                what: "p",
                got: p.len(),
                expected: self.n,
            });
        }
        let mut s = *self;
        for (i, pi) in p.iter().enumerate() {
            s.diag_min[i] += pi;
            s.diag_max[i] += pi;
        }
        Ok(s)
    }

    /// Dimension n.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Lower bound of B11ii.
    pub fn diag_min(&self, i: usize) -> f64 {
        self.diag_min.get(i).copied().unwrap_or(f64::NAN)
    }
    /// Upper bound of B11ii.
    pub fn diag_max(&self, i: usize) -> f64 {
        self.diag_max.get(i).copied().unwrap_or(f64::NAN)
    }
    /// Bound of |B11ij|, i ≠ j (0 on the diagonal).
    pub fn off_abs(&self, i: usize, j: usize) -> f64 {
        if i == j || i >= self.n || j >= self.n {
            0.0
        } else {
            self.off_abs[i][j]
        }
    }
    /// Σ_j≠i |B11ij| bound.
    pub fn off_row_sum(&self, i: usize) -> f64 {
        (0..self.n).map(|j| self.off_abs(i, j)).sum()
    }
    /// g1i = min B11ii − Σ_j≠i |B11ij| (Proposition 1).
    pub fn g1(&self, i: usize) -> f64 {
        self.diag_min(i) - self.off_row_sum(i)
    }
    /// g2i = max B11ii + Σ_j≠i |B11ij| (Proposition 1).
    pub fn g2(&self, i: usize) -> f64 {
        self.diag_max(i) + self.off_row_sum(i)
    }
}

pub(super) fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), SmcError> {
    if got == expected {
        Ok(())
    } else {
        Err(SmcError::LengthMismatch { what, got, expected })
    }
}
