//! `x' = A x + B u`, `y = C x + D u` (or the same as a difference equation): the matrices,
//! checked, and what they say by themselves (Markov parameters, relative degree, poles).

use nalgebra::{DMatrix, DVector};

use super::{poly, LinearError};
use crate::linalg::split::{eigenvalues_isolating, Eigenvalue};

/// A Markov parameter `C A^(k-1) B` counts as zero when it is below this fraction of
/// `|C A^(k-1)| |B|` (2-norms of the row and the column it is the product of): round-off, not a
/// gain. `D` counts as zero below this fraction of `|C| |B|`.
pub const MARKOV_TOL: f64 = 1e-10;

/// Sweeps of the balancing iteration at most (it settles in a few on every model tried; the
/// cap only bounds the work).
const BALANCE_SWEEPS: usize = 100;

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
pub(crate) fn check_finite(name: &'static str, m: &DMatrix<f64>) -> Result<(), LinearError> {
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

    /// The diagonal state scaling `d` (powers of two, so applying it is exact) that balances
    /// the system matrix `[[A, B], [C, 0]]`: with `x = diag(d) x~`, the model in `x~`
    /// (`D^-1 A D`, `D^-1 B`, `C D`) has each state's row and column of comparable size. This
    /// is the Parlett-Reinsch iteration of LAPACK's `gebal`, extended to `B` and `C` as in
    /// MATLAB's `ssbal`. A model whose coefficients span fifteen decades (a kHz resonance in
    /// SI units, a transfer function's companion form) becomes one whose entries do not; the
    /// relative degree, the poles, the zeros and the normal form are computed there.
    pub fn balancing(&self) -> DVector<f64> {
        let n = self.n();
        balancing_of(
            &self.a,
            &DMatrix::from_column_slice(n, 1, self.b.as_slice()),
            &DMatrix::from_row_slice(1, n, self.c.as_slice()),
        )
    }

    /// The model in balanced coordinates `x = diag(d) x~` (see [`StateSpace::balancing`]) and
    /// the scaling `d`. Its transfer function is the same to round-off (the scaling is exact).
    pub fn balanced(&self) -> (StateSpace, DVector<f64>) {
        let d = self.balancing();
        let n = self.n();
        let a = DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * d[j] / d[i]);
        let b = DVector::from_fn(n, |i, _| self.b[i] / d[i]);
        let c = DVector::from_fn(n, |i, _| self.c[i] * d[i]);
        (StateSpace { a, b, c, d: self.d }, d)
    }

    /// The relative degree (the delay in discrete time): `0` when `D != 0` (beyond
    /// [`MARKOV_TOL`]), else the first
    /// `k` with `C A^(k-1) B` nonzero (beyond [`MARKOV_TOL`]); read off the Markov
    /// parameters of the balanced model ([`StateSpace::balanced`]), never assumed. The test
    /// is invariant under scaling the input, the output, time and (through the balancing) the
    /// states.
    ///
    /// # Errors
    /// [`LinearError::ZeroTransferFunction`] when `D` and the first `n` Markov parameters
    /// vanish (then all do: the input never reaches the output).
    pub fn relative_degree(&self) -> Result<usize, LinearError> {
        self.balanced().0.markov_degree()
    }

    /// [`StateSpace::relative_degree`] of this model as it is (no balancing).
    pub(crate) fn markov_degree(&self) -> Result<usize, LinearError> {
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

    /// The poles: the eigenvalues of `A` (those a permutation isolates, such as the rigid
    /// body of a companion form, exactly: [`eigenvalues_isolating`]).
    ///
    /// # Errors
    /// [`LinearError::Eigen`] if the eigenvalue iteration fails.
    pub fn poles(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        let mut p = eigenvalues_isolating(self.balanced().0.a()).map_err(LinearError::Eigen)?;
        sort_eigenvalues(&mut p);
        Ok(p)
    }
}

/// The balancing of [`StateSpace::balancing`] for a model with any number of inputs (the
/// columns of `b`, `n x m`) and outputs (the rows of `c`, `p x n`): the diagonal state scaling
/// `d` (powers of two) that evens out the rows and columns of `[[A, B], [C, 0]]`.
///
/// The result must not depend on the units of the inputs, outputs or states, only on the
/// plant: `A` is balanced alone first (`gebal`), then each column of `B` and each row of `C`
/// (in those coordinates) is brought to the size of the balanced `A` by a power of two, and
/// only then are the three balanced together. Scaling an input or output by a power of two
/// leaves `d` as it is (up to the state scaling that undoes it), any other scaling moves it by
/// at most one binade; time scaling scales `A`, `B` and the target size alike.
pub(crate) fn balancing_of(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>) -> DVector<f64> {
    let n = a.nrows();
    let mut a = a.clone();
    let mut b = b.clone();
    let mut c = c.clone();
    let mut d = DVector::from_element(n, 1.0);
    let mut no_b = DMatrix::zeros(n, 0);
    let mut no_c = DMatrix::zeros(0, n);
    balance_sweeps(&mut a, &mut no_b, &mut no_c, &mut d);
    for i in 0..n {
        b.row_mut(i).unscale_mut(d[i]);
        c.column_mut(i).scale_mut(d[i]);
    }
    let size_a = a.iter().map(|v| v.abs()).sum::<f64>() / n as f64;
    if size_a > 0.0 && size_a.is_finite() {
        let to_size = |norm: f64| {
            if norm > 0.0 && norm.is_finite() {
                (size_a / norm).log2().round().clamp(-1000.0, 1000.0).exp2()
            } else {
                1.0
            }
        };
        for mut col in b.column_iter_mut() {
            let f = to_size(col.iter().map(|v| v.abs()).sum::<f64>());
            col.scale_mut(f);
        }
        for mut row in c.row_iter_mut() {
            let f = to_size(row.iter().map(|v| v.abs()).sum::<f64>());
            row.scale_mut(f);
        }
    }
    balance_sweeps(&mut a, &mut b, &mut c, &mut d);
    d
}

/// The Parlett-Reinsch sweeps on `[[A, B], [C, 0]]` (powers of two), applied to `a`, `b`, `c`
/// in place and accumulated into `d` (`x = diag(d) x~`).
fn balance_sweeps(
    a: &mut DMatrix<f64>,
    b: &mut DMatrix<f64>,
    c: &mut DMatrix<f64>,
    d: &mut DVector<f64>,
) {
    let n = a.nrows();
    for _ in 0..BALANCE_SWEEPS {
        let mut settled = true;
        for i in 0..n {
            // Off-diagonal 1-norms of state i's column (A and C) and row (A and B).
            let mut col = c.column(i).iter().map(|v| v.abs()).sum::<f64>();
            let mut row = b.row(i).iter().map(|v| v.abs()).sum::<f64>();
            for j in 0..n {
                if j != i {
                    col += a[(j, i)].abs();
                    row += a[(i, j)].abs();
                }
            }
            if col == 0.0 || row == 0.0 {
                continue;
            }
            let total = col + row;
            let mut f = 1.0;
            let (mut cs, mut rs) = (col, row);
            while cs < rs / 2.0 && f < 1e150 {
                f *= 2.0;
                cs *= 2.0;
                rs /= 2.0;
            }
            while cs >= rs * 2.0 && f > 1e-150 {
                f /= 2.0;
                cs /= 2.0;
                rs *= 2.0;
            }
            if cs + rs < 0.95 * total {
                settled = false;
                // x_i = f x~_i: column i times f, row i over f.
                d[i] *= f;
                for j in 0..n {
                    a[(j, i)] *= f;
                    a[(i, j)] /= f;
                }
                c.column_mut(i).scale_mut(f);
                b.row_mut(i).unscale_mut(f);
            }
        }
        if settled {
            break;
        }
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
    /// The 27 kg / 700 Hz double mass with a 0.2 ms Padé delay in raw SI coefficients (they
    /// span fifteen decades): the zeros are `2/T` (the Padé factor) and `-k/c` (the spring's
    /// damper), by hand.
    fn double_mass() -> (Vec<f64>, Vec<f64>, f64, f64) {
        let (m1, m2, delay) = (13.5, 13.5, 2e-4);
        let w = 2.0 * std::f64::consts::PI * 700.0;
        let k = w * w * m1 * m2 / (m1 + m2);
        let c = 2.0 * 0.01 * (k * m1 * m2 / (m1 + m2)).sqrt();
        let num = poly::mul(&[c, k], &[-delay / 2.0, 1.0]);
        let den = poly::mul(
            &[m1 * m2, (m1 + m2) * c, (m1 + m2) * k, 0.0, 0.0],
            &[delay / 2.0, 1.0],
        );
        (num, den, 2.0 / delay, -k / c)
    }

    #[test]
    fn balancing_is_exact_and_evens_out_a_companion_form() {
        let (num, den, _, _) = double_mass();
        let ss = StateSpace::from_tf(&num, &den).unwrap();
        let (bal, d) = ss.balanced();
        // Powers of two: the scaling is exact, the Markov parameters are the same to round-off.
        assert!(d.iter().all(|v| v.log2().fract() == 0.0), "{d}");
        for (h, hb) in ss.markov(6).iter().zip(bal.markov(6)) {
            assert!((h - hb).abs() <= 1e-13 * h.abs().max(1e-300), "{h} vs {hb}");
        }
        // The companion form's entries span 1e11; the balanced one's far less.
        let spread = |m: &DMatrix<f64>| {
            let nz: Vec<f64> = m.iter().filter(|v| **v != 0.0).map(|v| v.abs()).collect();
            nz.iter().cloned().fold(0.0, f64::max)
                / nz.iter().cloned().fold(f64::INFINITY, f64::min)
        };
        assert!(spread(ss.a()) > 1e11, "{}", spread(ss.a()));
        assert!(
            spread(bal.a()) < 1e6,
            "{} {} {} {}",
            spread(bal.a()),
            bal.a(),
            bal.b(),
            bal.c()
        );
    }

    #[test]
    fn a_raw_double_mass_has_its_zeros_by_hand() {
        let (num, den, pade, damper) = double_mass();
        let ss = StateSpace::from_tf(&num, &den).unwrap();
        assert_eq!(ss.relative_degree().unwrap(), 3);
        let nf = super::super::LinearNormalForm::new(&ss).unwrap();
        let z = nf.zeros().unwrap();
        assert_eq!(z.len(), 2);
        assert!((z[0].re - damper).abs() < 1e-9 * damper.abs(), "{z:?}");
        assert!((z[1].re - pade).abs() < 1e-9 * pade, "{z:?}");
        // Two poles at s = 0 (the rigid body), found as such.
        let p = ss.poles().unwrap();
        assert_eq!(
            p.iter().filter(|e| e.re.hypot(e.im) < 1e-6).count(),
            2,
            "{p:?}"
        );
        // The same plant with time in ms and the force in kN: the same zeros, rescaled.
        // G_ms(s) = 1e3 G(1e3 s): the coefficient of s^p times 1e3^p.
        let rescale = |p: &[f64], gain: f64| -> Vec<f64> {
            let n = p.len() - 1;
            p.iter()
                .enumerate()
                .map(|(i, v)| gain * v * 1e3f64.powi((n - i) as i32))
                .collect()
        };
        let ss_ms = StateSpace::from_tf(&rescale(&num, 1e3), &rescale(&den, 1.0)).unwrap();
        let nf_ms = super::super::LinearNormalForm::new(&ss_ms).unwrap();
        let z_ms = nf_ms.zeros().unwrap();
        assert!(
            (z_ms[1].re - pade * 1e-3).abs() < 1e-9 * pade * 1e-3,
            "{z_ms:?}"
        );
    }
}
