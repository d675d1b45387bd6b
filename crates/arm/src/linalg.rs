//! Small allocation-free linear algebra for the constraint layer: Cholesky of M, and
//! closed-form inverses, determinants and smallest singular values of m×m blocks (m ≤ 2).
use nalgebra::{DMatrix, DVector};

/// A small square block (m ≤ 2) in a fixed array.
pub(crate) type Small = [[f64; 2]; 2];

/// Inverse and determinant of the leading m×m block of `a` (m ∈ {1, 2}). A zero
/// determinant gives non-finite entries (never panics).
#[inline]
pub(crate) fn inv_small(m: usize, a: &Small) -> (Small, f64) {
    if m == 1 {
        let d = a[0][0];
        ([[1.0 / d, 0.0], [0.0, 0.0]], d)
    } else {
        let d = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        ([[a[1][1] / d, -a[0][1] / d], [-a[1][0] / d, a[0][0] / d]], d)
    }
}

/// Smallest singular value of the leading m×m block (m ∈ {1, 2}).
#[inline]
pub(crate) fn sigma_min_small(m: usize, a: &Small) -> f64 {
    if m == 1 {
        a[0][0].abs()
    } else {
        let f = a[0][0] * a[0][0] + a[0][1] * a[0][1] + a[1][0] * a[1][0] + a[1][1] * a[1][1];
        let d = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        // σ² are the roots of x² − f x + d² = 0; the small one without cancellation.
        let disc = (f * f - 4.0 * d * d).max(0.0).sqrt();
        let big = 0.5 * (f + disc);
        if big > 0.0 {
            (d * d / big).sqrt()
        } else {
            0.0
        }
    }
}

/// In-place Cholesky A = L Lᵀ (lower triangle holds L). False if A is not positive definite.
pub(crate) fn cholesky_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        // Also false for NaN.
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[(j, j)] = d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / d;
        }
    }
    true
}

/// Solve L Lᵀ x = b in place (L from [`cholesky_in_place`]).
pub(crate) fn cholesky_solve(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    let n = l.nrows();
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}
