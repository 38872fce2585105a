//! A fixed-size Gaussian elimination with partial pivoting, generic over the scalar so that
//! the same code runs on `f64` and on dual numbers (forward-mode automatic differentiation).

use num_dual::DualNum;

/// A real scalar or a dual number over `f64`: what the model is written against.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Solve `a x = b` for a small dense `N x N` system by Gaussian elimination with partial
/// pivoting on the real parts.
///
/// Returns `None` when a pivot is exactly zero or not finite (singular matrix). The caller
/// decides what that means (for the robot it cannot happen with validated parameters).
#[inline]
pub fn solve_dense<T: Scalar, const N: usize>(mut a: [[T; N]; N], mut b: [T; N]) -> Option<[T; N]> {
    for col in 0..N {
        // Pivot search on the real part.
        let mut piv = col;
        let mut best = a[col][col].re().abs();
        for (row, a_row) in a.iter().enumerate().skip(col + 1) {
            let v = a_row[col].re().abs();
            if v > best {
                best = v;
                piv = row;
            }
        }
        if best == 0.0 || !best.is_finite() {
            return None;
        }
        if piv != col {
            a.swap(piv, col);
            b.swap(piv, col);
        }
        let inv = a[col][col].recip();
        for row in col + 1..N {
            let factor = a[row][col] * inv;
            if factor.re() == 0.0 && factor == T::from(0.0) {
                continue;
            }
            let pivot_row = a[col];
            for (dst, &src) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *dst -= factor * src;
            }
            let t = b[col];
            b[row] -= factor * t;
        }
    }
    let mut x = b;
    for row in (0..N).rev() {
        let mut s = x[row];
        for k in row + 1..N {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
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
    }

    #[test]
    fn singular_is_none() {
        let a = [[1.0, 2.0], [2.0, 4.0]];
        assert!(solve_dense(a, [1.0, 1.0]).is_none());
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
}
