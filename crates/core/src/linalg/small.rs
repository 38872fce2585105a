//! A small dense Gaussian elimination with partial pivoting, generic over the scalar (so that
//! the same code runs on `f64` and on dual numbers: forward-mode automatic differentiation)
//! and over the dimension (static or known at run time).

use nalgebra::{Dim, Dyn, Matrix, StorageMut, U1};
use num_dual::DualNum;

/// A real scalar or a dual number over `f64`: what models are written against.
pub trait Scalar: DualNum<Primitive = f64> + nalgebra::Scalar + Copy + Send + Sync {}
impl<T: DualNum<Primitive = f64> + nalgebra::Scalar + Copy + Send + Sync> Scalar for T {}

/// Solve `a x = b` in place (`b` becomes `x`, `a` is overwritten by its factors) by Gaussian
/// elimination with partial pivoting on the real parts.
///
/// Returns `false` when a pivot is exactly zero or not finite (a singular matrix); the caller
/// decides what that means. On dual numbers the derivative parts follow the same operations,
/// so `x` carries the exact derivative of the solution.
#[inline]
pub fn solve_in_place<T: Scalar, D: Dim, SA, SB>(
    a: &mut Matrix<T, D, D, SA>,
    b: &mut Matrix<T, D, U1, SB>,
) -> bool
where
    SA: StorageMut<T, D, D>,
    SB: StorageMut<T, D, U1>,
{
    let n = b.len();
    for col in 0..n {
        // Pivot search on the real part.
        let mut piv = col;
        let mut best = a[(col, col)].re().abs();
        for row in col + 1..n {
            let v = a[(row, col)].re().abs();
            if v > best {
                best = v;
                piv = row;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return false;
        }
        if piv != col {
            a.swap_rows(piv, col);
            b.swap_rows(piv, col);
        }
        let inv = a[(col, col)].recip();
        for row in col + 1..n {
            let factor = a[(row, col)] * inv;
            // Skip exact zeros, on plain numbers only: a dual number with a zero real part may
            // carry a derivative (`sin` at 0), and its `==` compares the real parts alone.
            // A `Scalar` over `f64` with no derivative parts has the size of an `f64`.
            if std::mem::size_of::<T>() == std::mem::size_of::<f64>() && factor.re() == 0.0 {
                continue;
            }
            for k in col..n {
                let v = a[(col, k)];
                a[(row, k)] -= factor * v;
            }
            let t = b[col];
            b[row] -= factor * t;
        }
    }
    for row in (0..n).rev() {
        let mut s = b[row];
        for k in row + 1..n {
            s -= a[(row, k)] * b[k];
        }
        b[row] = s / a[(row, row)];
    }
    true
}

/// [`solve_in_place`] on a row-major `n x n` slice `a` (`n = b.len()`): the same elimination
/// without a matrix type, for callers that keep their work space in one buffer.
#[inline]
pub fn solve_rows_in_place<T: Scalar>(a: &mut [T], b: &mut [T]) -> bool {
    let n = b.len();
    if a.len() != n * n {
        return false;
    }
    let mut a =
        nalgebra::MatrixViewMut::from_slice_with_strides_generic(a, Dyn(n), Dyn(n), Dyn(n), Dyn(1));
    let mut b = nalgebra::DVectorViewMut::from_slice(b, n);
    solve_in_place(&mut a, &mut b)
}

/// Solve `a x = b` for a small `N x N` system given as arrays (see [`solve_in_place`]);
/// `None` for a singular matrix.
#[inline]
pub fn solve_dense<T: Scalar, const N: usize>(a: [[T; N]; N], b: [T; N]) -> Option<[T; N]> {
    let mut m = nalgebra::SMatrix::<T, N, N>::from_fn(|i, j| a[i][j]);
    let mut v = nalgebra::SVector::<T, N>::from_fn(|i, _| b[i]);
    solve_in_place(&mut m, &mut v).then(|| std::array::from_fn(|i| v[i]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};
    use num_dual::Dual64;

    #[test]
    fn solves_a_permuted_system_exactly() {
        // Needs pivoting: a[0][0] = 0.
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x_true: [f64; 3] = [1.0, -2.0, 3.0];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += a[i][j] * x_true[j];
            }
        }
        let x = solve_dense(a, b).expect("nonsingular");
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-14);
        }
        // The same on a run-time dimension.
        let mut m = DMatrix::from_fn(3, 3, |i, j| a[i][j]);
        let mut v = DVector::from_vec(b.to_vec());
        assert!(solve_in_place(&mut m, &mut v));
        for i in 0..3 {
            assert_eq!(v[i], x[i]);
        }
        // And row-major in a slice.
        let mut flat: Vec<f64> = a.iter().flatten().copied().collect();
        let mut v = b;
        assert!(solve_rows_in_place(&mut flat, &mut v));
        assert_eq!(v, x);
    }

    #[test]
    fn singular_is_none() {
        let a = [[1.0, 2.0], [2.0, 4.0]];
        assert!(solve_dense(a, [1.0, 1.0]).is_none());
        assert!(solve_dense([[f64::NAN, 0.0], [0.0, 1.0]], [1.0, 1.0]).is_none());
    }

    #[test]
    fn dual_derivative_matches_hand_derivative() {
        // a(s) = [[2+s, 1], [1, 3]], b = [1, 2]; x(s) = a(s)^-1 b.
        // det = 5 + 3s; x0 = (3 - 2)/det = 1/det; dx0/ds at 0 = -3/25.
        let s = Dual64::new(0.0, 1.0);
        let one = Dual64::from(1.0);
        let a = [[Dual64::from(2.0) + s, one], [one, Dual64::from(3.0)]];
        let x = solve_dense(a, [one, Dual64::from(2.0)]).expect("nonsingular");
        assert!((x[0].re - 0.2).abs() < 1e-15);
        assert!((x[0].eps + 3.0 / 25.0).abs() < 1e-15);
    }

    #[test]
    fn derivatives_through_entries_with_a_zero_value_are_kept() {
        // d/dt of the solution of [[1, sin t], [sin t, 2]] x = (1, 0) at t = 0: with
        // s = sin t, x0 = 2 / (2 - s^2) and x1 = -s / (2 - s^2), so x1' = -1/2 at t = 0.
        use num_dual::Dual64;
        let s = Dual64::new(0.0, 1.0).sin();
        let mut m = nalgebra::Matrix2::new(Dual64::from(1.0), s, s, Dual64::from(2.0));
        let mut v = nalgebra::Vector2::new(Dual64::from(1.0), Dual64::from(0.0));
        assert!(solve_in_place(&mut m, &mut v));
        assert_eq!(v[1].re, 0.0);
        assert!((v[1].eps + 0.5).abs() < 1e-15, "{}", v[1].eps);
    }
}
