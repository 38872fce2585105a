//! `x' = A x + B u`, `y = C x + D u` (or the same as a difference equation): the matrices,
//! checked, and what they say by themselves (Markov parameters, relative degree, poles).

use nalgebra::{DMatrix, DVector};

use super::{poly, LinearError};
use crate::linalg::split::{eigenvalues, Eigenvalue};

/// A Markov parameter `C A^(k-1) B` counts as zero when it is below this fraction of
/// `|C A^(k-1)| |B|` (2-norms of the row and the column it is the product of): round-off, not a
/// gain. `D` counts as zero below this fraction of `|C| |B|`.
pub const MARKOV_TOL: f64 = 1e-10;

/// The largest state dimension accepted (the dense algebra is `O(n^3)`).
pub const MAX_STATES: usize = 1000;

/// A SISO state-space model `(A, B, C, D)` with finite entries and matching sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
    d: f64,
}

/// [`LinearError::NonFinite`] naming the first non-finite entry of a matrix (row-major).
fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), LinearError> {
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            let value = m[(i, j)];
            if !value.is_finite() {
                return Err(LinearError::NonFinite {
                    name,
                    row: i,
                    col: j,
                    value,
                });
            }
        }
    }
    Ok(())
}

impl StateSpace {
    /// The model `x' = A x + B u`, `y = C x + D u` (`A` is `n x n`, `B` `n x 1`, `C` given as
    /// its `n` entries).
    ///
    /// # Errors
    /// [`LinearError::Dimension`] for sizes that do not match, [`LinearError::NonFinite`]
    /// naming the entry, [`LinearError::NoStates`] for `n = 0`, [`LinearError::TooLarge`].
    pub fn new(
        a: DMatrix<f64>,
        b: DVector<f64>,
        c: DVector<f64>,
        d: f64,
    ) -> Result<Self, LinearError> {
        let n = a.nrows();
        if n == 0 {
            return Err(LinearError::NoStates);
        }
        if n > MAX_STATES {
            return Err(LinearError::TooLarge { n, max: MAX_STATES });
        }
        if a.ncols() != n {
            return Err(LinearError::Dimension {
                name: "A",
                rows: a.nrows(),
                cols: a.ncols(),
                expected: format!("square ({n} x {n})"),
            });
        }
        for (name, len) in [("B", b.len()), ("C", c.len())] {
            if len != n {
                let (rows, cols) = if name == "B" { (len, 1) } else { (1, len) };
                return Err(LinearError::Dimension {
                    name,
                    rows,
                    cols,
                    expected: if name == "B" {
                        format!("{n} x 1 (one input)")
                    } else {
                        format!("1 x {n} (one output)")
                    },
                });
            }
        }
        check_finite("A", &a)?;
        check_finite("B", &DMatrix::from_column_slice(n, 1, b.as_slice()))?;
        check_finite("C", &DMatrix::from_row_slice(1, n, c.as_slice()))?;
        if !d.is_finite() {
            return Err(LinearError::NonFinite {
                name: "D",
                row: 0,
                col: 0,
                value: d,
            });
        }
        Ok(Self { a, b, c, d })
    }

    /// The model from rows of `A` (each of length `n`), `B` and `C` as lists of `n` values.
    ///
    /// # Errors
    /// As [`StateSpace::new`]; [`LinearError::Dimension`] for ragged rows of `A`.
    pub fn from_rows(a: &[Vec<f64>], b: &[f64], c: &[f64], d: f64) -> Result<Self, LinearError> {
        let n = a.len();
        if let Some((i, row)) = a.iter().enumerate().find(|(_, r)| r.len() != n) {
            return Err(LinearError::Dimension {
                name: "A",
                rows: n,
                cols: row.len(),
                expected: format!("square ({n} x {n}; row {i} has {} entries)", row.len()),
            });
        }
        let am = DMatrix::from_fn(n, n, |i, j| a[i][j]);
        Self::new(
            am,
            DVector::from_column_slice(b),
            DVector::from_column_slice(c),
            d,
        )
    }

    /// The controllable canonical realisation of `G = num / den` (coefficients highest power
    /// first; leading zeros are ignored), as `scipy.signal.tf2ss` builds it: `A` the companion
    /// matrix of the monic denominator (first row `-a_1 .. -a_n`), `B = e_1`, `D` the
    /// direct feedthrough `b_0` and `C` the numerator of the strictly proper part.
    ///
    /// # Errors
    /// [`LinearError::NonFinite`], [`LinearError::ZeroDenominator`],
    /// [`LinearError::ZeroTransferFunction`] (`num = 0`), [`LinearError::Improper`]
    /// (`deg num > deg den`), [`LinearError::NoStates`] (a static gain: `deg den = 0`).
    pub fn from_tf(num: &[f64], den: &[f64]) -> Result<Self, LinearError> {
        for (name, p) in [("num", num), ("den", den)] {
            if let Some(k) = p.iter().position(|v| !v.is_finite()) {
                return Err(LinearError::NonFinite {
                    name,
                    row: 0,
                    col: k,
                    value: p[k],
                });
            }
        }
        let den_t = poly::trim(den);
        if den_t.is_empty() {
            return Err(LinearError::ZeroDenominator { len: den.len() });
        }
        let num_t = poly::trim(num);
        if num_t.is_empty() {
            return Err(LinearError::ZeroTransferFunction);
        }
        let n = den_t.len() - 1;
        if num_t.len() > den_t.len() {
            return Err(LinearError::Improper {
                num: num_t.len() - 1,
                den: n,
            });
        }
        if n == 0 {
            return Err(LinearError::NoStates);
        }
        let lead = den_t[0];
        let a_coef: Vec<f64> = den_t.iter().map(|v| v / lead).collect();
        let mut b_coef = vec![0.0; n + 1 - num_t.len()];
        b_coef.extend(num_t.iter().map(|v| v / lead));
        let d = b_coef[0];
        let c: Vec<f64> = (1..=n).map(|i| b_coef[i] - d * a_coef[i]).collect();
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == 0 {
                -a_coef[j + 1]
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let mut b = DVector::zeros(n);
        b[0] = 1.0;
        Self::new(a, b, DVector::from_vec(c), d)
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// `B` (the input column).
    pub fn b(&self) -> &DVector<f64> {
        &self.b
    }

    /// `C` (the output row, as a vector).
    pub fn c(&self) -> &DVector<f64> {
        &self.c
    }

    /// `D`.
    pub fn d(&self) -> f64 {
        self.d
    }

    /// The state dimension `n`.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// `C A^k` (as a vector), for `k = 0, 1, ..`.
    pub fn c_a_pow(&self, k: usize) -> DVector<f64> {
        let mut row = self.c.clone();
        for _ in 0..k {
            row = self.a.tr_mul(&row);
        }
        row
    }

    /// The Markov parameters `h_0 = D`, `h_k = C A^(k-1) B` for `k = 1..=count`.
    pub fn markov(&self, count: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(count + 1);
        out.push(self.d);
        let mut row = self.c.clone();
        for _ in 0..count {
            out.push(row.dot(&self.b));
            row = self.a.tr_mul(&row);
        }
        out
    }

    /// The relative degree (the delay in discrete time): `0` when `D != 0` (beyond
    /// [`MARKOV_TOL`]), else the first
    /// `k` with `C A^(k-1) B` nonzero (beyond [`MARKOV_TOL`]); read off the Markov
    /// parameters, never assumed.
    ///
    /// # Errors
    /// [`LinearError::ZeroTransferFunction`] when `D` and the first `n` Markov parameters
    /// vanish (then all do: the input never reaches the output).
    pub fn relative_degree(&self) -> Result<usize, LinearError> {
        let nb = self.b.norm();
        if self.d != 0.0 && self.d.abs() > MARKOV_TOL * self.c.norm() * nb {
            return Ok(0);
        }
        let mut row = self.c.clone();
        for k in 1..=self.n() {
            // h_k against the size of its own factors |C A^(k-1)| |B|: round-off, or a gain.
            let h = row.dot(&self.b);
            if h != 0.0 && h.abs() > MARKOV_TOL * row.norm() * nb {
                return Ok(k);
            }
            row = self.a.tr_mul(&row);
        }
        Err(LinearError::ZeroTransferFunction)
    }

    /// The poles: the eigenvalues of `A`.
    ///
    /// # Errors
    /// [`LinearError::Eigen`] if the eigenvalue iteration fails.
    pub fn poles(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        let mut p = eigenvalues(&self.a).map_err(LinearError::Eigen)?;
        sort_eigenvalues(&mut p);
        Ok(p)
    }
}

/// Sort eigenvalues by real part, then imaginary part (a stable order for reports).
pub(crate) fn sort_eigenvalues(v: &mut [Eigenvalue]) {
    v.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tf_realisation_has_the_transfer_function() {
        // G = (1 - s)/((s+1)(s+2)(s+3)): h_1 = 0, h_2 = C B... relative degree 2.
        let ss = StateSpace::from_tf(&[-1.0, 1.0], &[1.0, 6.0, 11.0, 6.0]).unwrap();
        assert_eq!(ss.n(), 3);
        assert_eq!(ss.relative_degree().unwrap(), 2);
        // G(s) = C (sI - A)^{-1} B + D at s = 2: (1 - 2)/(3*4*5) = -1/60.
        let s = 2.0;
        let m = DMatrix::<f64>::identity(3, 3) * s - ss.a();
        let x = m.lu().solve(ss.b()).unwrap();
        assert!((ss.c().dot(&x) + ss.d() + 1.0 / 60.0).abs() < 1e-15);
        // Markov parameters from the series of G at infinity: G = -s^-2 + 7 s^-3 + ...
        let h = ss.markov(3);
        assert_eq!(h[0], 0.0);
        assert_eq!(h[1], 0.0);
        assert_eq!(h[2], -1.0);
        assert_eq!(h[3], 7.0);
    }

    #[test]
    fn biproper_tf_has_relative_degree_zero() {
        // (2 s + 1)/(s + 3) = 2 - 5/(s + 3).
        let ss = StateSpace::from_tf(&[2.0, 1.0], &[1.0, 3.0]).unwrap();
        assert_eq!(ss.d(), 2.0);
        assert_eq!(ss.c()[0], -5.0);
        assert_eq!(ss.relative_degree().unwrap(), 0);
    }

    #[test]
    fn bad_models_are_named() {
        assert!(matches!(
            StateSpace::from_tf(&[1.0, 0.0, 0.0], &[1.0, 1.0]),
            Err(LinearError::Improper { num: 2, den: 1 })
        ));
        assert!(matches!(
            StateSpace::from_tf(&[0.0], &[1.0, 1.0]),
            Err(LinearError::ZeroTransferFunction)
        ));
        assert!(matches!(
            StateSpace::from_tf(&[1.0], &[0.0, 0.0]),
            Err(LinearError::ZeroDenominator { len: 2 })
        ));
        assert!(matches!(
            StateSpace::from_tf(&[1.0], &[2.0]),
            Err(LinearError::NoStates)
        ));
        assert!(matches!(
            StateSpace::from_tf(&[f64::NAN], &[1.0, 2.0]),
            Err(LinearError::NonFinite { name: "num", .. })
        ));
        let e = StateSpace::from_rows(
            &[vec![0.0, 1.0], vec![f64::INFINITY, 0.0]],
            &[0.0, 1.0],
            &[1.0, 0.0],
            0.0,
        )
        .unwrap_err();
        assert!(
            matches!(
                e,
                LinearError::NonFinite {
                    name: "A",
                    row: 1,
                    col: 0,
                    ..
                }
            ),
            "{e}"
        );
        let e = StateSpace::from_rows(&[vec![0.0, 1.0], vec![0.0]], &[0.0, 1.0], &[1.0, 0.0], 0.0)
            .unwrap_err();
        assert!(e.to_string().contains("row 1 has 1"), "{e}");
        let e = StateSpace::from_rows(
            &[vec![0.0, 1.0], vec![0.0, 0.0]],
            &[0.0, 1.0, 2.0],
            &[1.0, 0.0],
            0.0,
        )
        .unwrap_err();
        assert!(e.to_string().contains("B is 3 x 1"), "{e}");
        // Input that never reaches the output.
        let ss = StateSpace::from_rows(
            &[vec![-1.0, 0.0], vec![0.0, -2.0]],
            &[1.0, 0.0],
            &[0.0, 1.0],
            0.0,
        )
        .unwrap();
        assert!(matches!(
            ss.relative_degree(),
            Err(LinearError::ZeroTransferFunction)
        ));
    }
}
