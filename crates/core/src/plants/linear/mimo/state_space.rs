//! A square state-space model with `m` inputs and `m` outputs, checked, and what it says by
//! itself: the vector relative degree, the decoupling matrix, the poles, the static gain.

use nalgebra::{DMatrix, DVector};

use super::super::state_space::{balancing_of, check_finite, sort_eigenvalues};
use super::super::{LinearError, MARKOV_TOL, MAX_STATES};
use crate::linalg::split::{condition_number, eigenvalues_isolating, Eigenvalue};

/// The most inputs (and outputs) of a square plant.
pub const MAX_CHANNELS: usize = 64;

/// Conditioning (rows and columns equilibrated) above which the decoupling matrix is singular.
pub const MAX_DECOUPLING_CONDITION: f64 = 1e12;

/// A square model `x' = A x + B u`, `y = C x + D u` (or the same as a difference equation)
/// with `A` `n x n`, `B` `n x m`, `C` `m x n` and `D` `m x m`, every entry finite.
#[derive(Debug, Clone, PartialEq)]
pub struct MimoStateSpace {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    d: DMatrix<f64>,
}

/// A matrix from rows, [`LinearError::Dimension`] for ragged ones.
fn from_rows(name: &'static str, rows: &[Vec<f64>]) -> Result<DMatrix<f64>, LinearError> {
    let cols = rows.first().map_or(0, Vec::len);
    if let Some((i, row)) = rows.iter().enumerate().find(|(_, r)| r.len() != cols) {
        return Err(LinearError::Dimension {
            name,
            rows: rows.len(),
            cols: row.len(),
            expected: format!(
                "rows of equal length (row 0 has {cols}, row {i} has {})",
                row.len()
            ),
        });
    }
    Ok(DMatrix::from_fn(rows.len(), cols, |i, j| rows[i][j]))
}

impl MimoStateSpace {
    /// The model from its matrices.
    ///
    /// # Errors
    /// [`LinearError::NoStates`] for `n = 0`, [`LinearError::TooLarge`],
    /// [`LinearError::NotSquare`] when the inputs (columns of `B`) and outputs (rows of `C`)
    /// differ in number, [`LinearError::Dimension`] for other sizes that do not match,
    /// [`LinearError::NonFinite`] naming the entry.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, LinearError> {
        let n = a.nrows();
        if n == 0 {
            return Err(LinearError::NoStates);
        }
        if n > MAX_STATES {
            return Err(LinearError::TooLarge { n, max: MAX_STATES });
        }
        let dim = |name, m: &DMatrix<f64>, expected: String| LinearError::Dimension {
            name,
            rows: m.nrows(),
            cols: m.ncols(),
            expected,
        };
        if a.ncols() != n {
            return Err(dim("A", &a, format!("square ({n} x {n})")));
        }
        if b.nrows() != n {
            return Err(dim("B", &b, format!("{n} rows (one per state)")));
        }
        if c.ncols() != n {
            return Err(dim("C", &c, format!("{n} columns (one per state)")));
        }
        let m = b.ncols();
        if c.nrows() != m {
            return Err(LinearError::NotSquare {
                inputs: m,
                outputs: c.nrows(),
            });
        }
        if m == 0 {
            return Err(dim("B", &b, "at least one column (one per input)".into()));
        }
        if m > MAX_CHANNELS {
            return Err(dim("B", &b, format!("at most {MAX_CHANNELS} inputs")));
        }
        // D = 0 may be given as an empty matrix.
        let d = if d.is_empty() {
            DMatrix::zeros(m, m)
        } else {
            d
        };
        if d.nrows() != m || d.ncols() != m {
            return Err(dim("D", &d, format!("{m} x {m} (outputs x inputs)")));
        }
        check_finite("A", &a)?;
        check_finite("B", &b)?;
        check_finite("C", &c)?;
        check_finite("D", &d)?;
        Ok(Self { a, b, c, d })
    }

    /// The model from rows of each matrix (`D` may be empty for zero).
    ///
    /// # Errors
    /// As [`MimoStateSpace::new`]; [`LinearError::Dimension`] for ragged rows.
    pub fn from_rows(
        a: &[Vec<f64>],
        b: &[Vec<f64>],
        c: &[Vec<f64>],
        d: &[Vec<f64>],
    ) -> Result<Self, LinearError> {
        Self::new(
            from_rows("A", a)?,
            from_rows("B", b)?,
            from_rows("C", c)?,
            from_rows("D", d)?,
        )
    }

    /// `A`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// `B` (`n x m`).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// `C` (`m x n`).
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }

    /// `D` (`m x m`).
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }

    /// The state dimension `n`.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The number of inputs (and outputs) `m`.
    pub fn m(&self) -> usize {
        self.b.ncols()
    }

    /// The model in balanced coordinates `x = diag(d) x~` (the Parlett-Reinsch scaling of
    /// [`StateSpace::balancing`](super::super::StateSpace::balancing) with every input and
    /// output) and the scaling `d` (powers of two: exact).
    pub fn balanced(&self) -> (MimoStateSpace, DVector<f64>) {
        let s = balancing_of(&self.a, &self.b, &self.c);
        let n = self.n();
        let a = DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * s[j] / s[i]);
        let b = DMatrix::from_fn(n, self.m(), |i, j| self.b[(i, j)] / s[i]);
        let c = DMatrix::from_fn(self.m(), n, |i, j| self.c[(i, j)] * s[j]);
        (
            MimoStateSpace {
                a,
                b,
                c,
                d: self.d.clone(),
            },
            s,
        )
    }

    /// The vector relative degree `(r_1, .., r_m)` (per-output delays in discrete time) of
    /// the balanced model: `r_i = 0` when row `i` of `D` is nonzero, else the first `k` with
    /// `c_i A^(k-1) B` nonzero. An entry counts as nonzero beyond [`MARKOV_TOL`] times the size
    /// of its own factors `|c_i A^(k-1)| |b_j|`, so the test is invariant under scaling any
    /// input, output, state or time.
    ///
    /// # Errors
    /// [`LinearError::OutputNotReached`] when no input reaches an output (its row of `D` and
    /// its first `n` Markov parameters vanish: then all do).
    pub fn relative_degrees(&self) -> Result<Vec<usize>, LinearError> {
        self.balanced().0.markov_degrees()
    }

    /// [`MimoStateSpace::relative_degrees`] of this model as it is.
    pub(crate) fn markov_degrees(&self) -> Result<Vec<usize>, LinearError> {
        let m = self.m();
        let col_norms: Vec<f64> = (0..m).map(|j| self.b.column(j).norm()).collect();
        let nonzero =
            |h: f64, row: f64, j: usize| h != 0.0 && h.abs() > MARKOV_TOL * row * col_norms[j];
        (0..m)
            .map(|i| {
                let mut row = self.c.row(i).transpose();
                if (0..m).any(|j| nonzero(self.d[(i, j)], row.norm(), j)) {
                    return Ok(0);
                }
                for k in 1..=self.n() {
                    let norm = row.norm();
                    if (0..m).any(|j| nonzero(row.dot(&self.b.column(j)), norm, j)) {
                        return Ok(k);
                    }
                    row = self.a.tr_mul(&row);
                }
                Err(LinearError::OutputNotReached { output: i })
            })
            .collect()
    }

    /// `c_i A^k` as a column vector.
    pub fn c_a_pow(&self, i: usize, k: usize) -> DVector<f64> {
        let mut row = self.c.row(i).transpose();
        for _ in 0..k {
            row = self.a.tr_mul(&row);
        }
        row
    }

    /// The decoupling matrix for the relative degrees `r`: row `i` is `c_i A^(r_i - 1) B`
    /// (row `i` of `D` for `r_i = 0`), the coefficients of `u` in `y_i^(r_i)`.
    pub fn decoupling(&self, r: &[usize]) -> DMatrix<f64> {
        let m = self.m();
        let mut out = DMatrix::zeros(m, m);
        for (i, &ri) in r.iter().enumerate() {
            let row = if ri == 0 {
                self.d.row(i).into_owned()
            } else {
                (self.c_a_pow(i, ri - 1).transpose() * &self.b).into_owned()
            };
            out.set_row(i, &row);
        }
        out
    }

    /// The poles: the eigenvalues of `A` (of the balanced model).
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn poles(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        let mut p = eigenvalues_isolating(self.balanced().0.a()).map_err(LinearError::Eigen)?;
        sort_eigenvalues(&mut p);
        Ok(p)
    }

    /// The static gain `G(0) = D - C A^{-1} B` (discrete: `G(1) = D + C (I - A)^{-1} B`).
    ///
    /// # Errors
    /// [`LinearError::PoleAtRest`] when `A` (or `I - A`) is singular.
    pub fn dc_gain(&self, discrete: bool) -> Result<DMatrix<f64>, LinearError> {
        let n = self.n();
        let (bal, _) = self.balanced();
        let m = if discrete {
            DMatrix::identity(n, n) - bal.a()
        } else {
            -bal.a().clone()
        };
        let cond = condition_number(&m);
        let solved = m
            .lu()
            .solve(bal.b())
            .filter(|_| cond.is_finite() && cond < 1e14)
            .ok_or(LinearError::PoleAtRest { discrete })?;
        Ok(&self.d + bal.c() * solved)
    }
}

/// The 2-norm condition number of `m` with its rows and then its columns scaled to unit norm
/// (the units of the inputs and of the outputs' derivatives do not make it look singular).
pub(crate) fn equilibrated_condition(m: &DMatrix<f64>) -> f64 {
    let mut e = m.clone();
    for mut row in e.row_iter_mut() {
        let norm = row.norm();
        if norm > 0.0 {
            row.unscale_mut(norm);
        }
    }
    for mut col in e.column_iter_mut() {
        let norm = col.norm();
        if norm > 0.0 {
            col.unscale_mut(norm);
        }
    }
    condition_number(&e)
}
