//! Allocation-free dense Cholesky on caller-owned storage (row-major `n × n`).
//!
//! Used for the mass matrix `M(q)` of eq. (14): `M = L Lᵀ`, then `M⁻¹ b` by two
//! triangular solves. For the single plane constraint (m = 1) the Schur complement
//! `S = J M⁻¹ Jᵀ` is a scalar, so the saddle-point system of the index-1 form needs
//! nothing beyond this factorisation.

/// Factor the symmetric positive-definite row-major `a` (n × n) in place: on return the
/// lower triangle holds `L` with `a = L Lᵀ` (the strict upper triangle is left as is) and
/// `inv_diag[i] = 1 / L_ii`. Returns `false` (and leaves `a` partly overwritten) when a
/// pivot is not positive and finite.
#[inline]
pub fn cholesky_in_place(a: &mut [f64], inv_diag: &mut [f64], n: usize) -> bool {
    let a = &mut a[..n * n];
    let inv_diag = &mut inv_diag[..n];
    for j in 0..n {
        let (upper, lower) = a.split_at_mut(j * n);
        let _ = upper;
        let (row_j, rest) = lower.split_at_mut(n);
        let d = row_j[j] - row_j[..j].iter().map(|l| l * l).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let djj = d.sqrt();
        row_j[j] = djj;
        let inv = 1.0 / djj;
        inv_diag[j] = inv;
        for row_i in rest.chunks_exact_mut(n) {
            let s = row_i[j] - row_i[..j].iter().zip(&row_j[..j]).map(|(x, y)| x * y).sum::<f64>();
            row_i[j] = s * inv;
        }
    }
    true
}

/// Solve `L Lᵀ x = b` in place (`b` becomes `x`), `l`, `inv_diag` from [`cholesky_in_place`].
#[inline]
pub fn cholesky_solve(l: &[f64], inv_diag: &[f64], n: usize, b: &mut [f64]) {
    let l = &l[..n * n];
    let inv_diag = &inv_diag[..n];
    let b = &mut b[..n];
    // forward: L y = b
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        let s = b[i] - row.iter().zip(&b[..i]).map(|(x, y)| x * y).sum::<f64>();
        b[i] = s * inv_diag[i];
    }
    // backward: Lᵀ x = y
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s * inv_diag[i];
    }
}

#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn spd(n: usize, seed: &[f64]) -> Vec<f64> {
        // A = B Bᵀ + n I
        let b: Vec<f64> = (0..n * n).map(|i| seed[i % seed.len()] * ((i * 7 % 5) as f64 - 2.0)).collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let mut s = 0.0;
                for k in 0..n {
                    s += b[i * n + k] * b[j * n + k];
                }
                a[i * n + j] = s + if i == j { n as f64 } else { 0.0 };
            }
        }
        a
    }

    proptest! {
        #[test]
        fn solve_matches_product(n in 1usize..8, seed in proptest::collection::vec(-2.0f64..2.0, 1..20),
                                 x in proptest::collection::vec(-5.0f64..5.0, 8)) {
            let a = spd(n, &seed);
            // b = A x
            let mut b = vec![0.0; n];
            for i in 0..n { b[i] = (0..n).map(|j| a[i*n+j]*x[j]).sum(); }
            let mut l = a.clone();
            let mut inv = vec![0.0; n];
            prop_assert!(cholesky_in_place(&mut l, &mut inv, n));
            cholesky_solve(&l, &inv, n, &mut b);
            for i in 0..n { prop_assert!((b[i]-x[i]).abs() < 1e-9 * (1.0 + x[i].abs())); }
        }
    }

    #[test]
    fn rejects_indefinite() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        let mut inv = vec![0.0; 2];
        assert!(!cholesky_in_place(&mut a, &mut inv, 2));
        let mut b = vec![f64::NAN];
        assert!(!cholesky_in_place(&mut b, &mut inv, 1));
    }
}
