//! In-place dense Cholesky factorisation and triangular solves on column-major storage.
//! The reduced solve factors the 36×36 vdot Hessian block every tick; doing it in place in
//! a preallocated matrix keeps the tick free of allocation.

use nalgebra::DMatrix;

/// Overwrites the lower triangle of the symmetric positive definite `a` with L, a = L Lᵀ.
/// Only the lower triangle of `a` is read; the strict upper triangle is left as it was.
/// Returns the failing pivot index and value when `a` is not positive definite.
pub fn cholesky_in_place(a: &mut DMatrix<f64>) -> Result<(), (usize, f64)> {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    let d = a.as_mut_slice();
    for j in 0..n {
        let pivot = d[j * n + j];
        if !(pivot > 0.0 && pivot.is_finite()) {
            return Err((j, pivot));
        }
        let l_jj = pivot.sqrt();
        d[j * n + j] = l_jj;
        for i in j + 1..n {
            d[j * n + i] /= l_jj;
        }
        // Right-looking update of the trailing lower triangle, column by column.
        for k in j + 1..n {
            let l_kj = d[j * n + k];
            if l_kj == 0.0 {
                continue;
            }
            let (head, tail) = d.split_at_mut(k * n);
            let col_j = &head[j * n..j * n + n];
            let col_k = &mut tail[..n];
            for i in k..n {
                col_k[i] -= col_j[i] * l_kj;
            }
        }
    }
    Ok(())
}

/// Solves L x = b in place, with L the lower triangle of `l`.
pub fn solve_lower_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let d = l.as_slice();
    for j in 0..n {
        let x_j = b[j] / d[j * n + j];
        b[j] = x_j;
        if x_j != 0.0 {
            for i in j + 1..n {
                b[i] -= d[j * n + i] * x_j;
            }
        }
    }
}

/// Solves Lᵀ x = b in place, with L the lower triangle of `l`.
pub fn solve_lower_transpose_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let d = l.as_slice();
    for j in (0..n).rev() {
        let col = &d[j * n..j * n + n];
        let mut s = b[j];
        for i in j + 1..n {
            s -= col[i] * b[i];
        }
        b[j] = s / col[j];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factor_and_solve_match_nalgebra() {
        let n = 7;
        let b = DMatrix::from_fn(n, n, |i, j| ((i * 3 + j * 5) % 11) as f64 / 7.0 - 0.6);
        let a = &b * b.transpose() + DMatrix::identity(n, n) * 0.3;
        let mut l = a.clone();
        cholesky_in_place(&mut l).unwrap();
        let reference = a.clone().cholesky().unwrap();
        let rhs: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
        let mut x = rhs.clone();
        solve_lower_in_place(&l, &mut x);
        solve_lower_transpose_in_place(&l, &mut x);
        let x_ref = reference.solve(&nalgebra::DVector::from_vec(rhs));
        for i in 0..n {
            assert!(
                (x[i] - x_ref[i]).abs() < 1e-12,
                "{i}: {} vs {}",
                x[i],
                x_ref[i]
            );
        }
    }

    #[test]
    fn indefinite_matrix_is_rejected() {
        let mut a = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        assert_eq!(cholesky_in_place(&mut a).unwrap_err().0, 1);
    }
}
