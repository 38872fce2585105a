//! The normal form of a linear plant, the same algebra in continuous and discrete time.
//!
//! With relative degree `r` (the delay `d` in discrete time) and `g = C A^(r-1) B` (`g = D`
//! for `r = 0`), the coordinates are `xi = (C x, C A x, .., C A^(r-1) x)` (the output and its
//! first `r - 1` derivatives, or the next `r - 1` samples) and `eta = N x`, where the rows of
//! `N` are an orthonormal basis of the vectors orthogonal to `B` and to `C, .., C A^(r-2)`
//! (so `N B = 0` and `T = [C; ..; C A^(r-1); N]` is invertible). Then, writing `y^(r)` for
//! the `r`-th derivative (or `y[k + r]`),
//!
//! ```text
//! u    = (y^(r) - C A^r x) / g
//! eta' = N (A - B C A^r / g) x + (N B / g) y^(r) = Q eta + R xi + b y^(r)
//! ```
//!
//! with `x = T^{-1} (xi, eta)`. The eigenvalues of `Q` are the transmission zeros (`b = 0`
//! unless `r = 0`, where `N = I`). Any other complement `N` changes the coordinates, not the
//! zeros, `u_d` or `x_d`. A continuous plant's form is anchored at its rest
//! ([`LinearNormalForm::continuous`]: `eta = N x - e y`, at rest 0 for every constant output).

use nalgebra::{DMatrix, DVector};

use super::state_space::{balancing_of, sort_eigenvalues};
use super::{LinearError, StateSpace};
use crate::linalg::split::{condition_number, eigenvalues, Eigenvalue};

/// Conditioning above which the coordinates `T` are refused.
const MAX_CONDITION: f64 = 1e12;

/// The normal form of a [`StateSpace`]: `u = (y^(r) - C A^r x) / g`, `eta' = Q eta + R xi + b y^(r)`, with `xi = (C x, .., C A^(r-1) x)`, `eta = N x`, `N B = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearNormalForm {
    /// The relative degree (delay) `r`.
    pub r: usize,
    /// `g = C A^(r-1) B` (`D` for `r = 0`).
    pub g: f64,
    /// `T`: `(xi, eta) = T x`.
    pub t: DMatrix<f64>,
    /// `T^{-1}`.
    pub t_inv: DMatrix<f64>,
    /// `Q` (`m x m`, `m = n - r`): its eigenvalues are the zeros.
    pub q: DMatrix<f64>,
    /// `R` (`m x r`).
    pub r_xi: DMatrix<f64>,
    /// `b = N B / g` (`m`; zero unless `r = 0`, or `r = 1` in the anchored form of
    /// [`LinearNormalForm::continuous`]).
    pub b_top: DVector<f64>,
    /// `u = u_xi . xi + u_eta . eta + y^(r) / g`: the `xi` part.
    pub u_xi: DVector<f64>,
    /// The `eta` part.
    pub u_eta: DVector<f64>,
    /// For a form anchored at its rest ([`LinearNormalForm::continuous`],
    /// [`LinearNormalForm::discrete`]): `1 / G(0)` (or `1 / G(1)`; 0 where `G` is infinite,
    /// a rigid body or an integrator), the input per unit of a constant output, at which
    /// `eta = 0`. `None` for a form not anchored.
    pub rest_gain: Option<f64>,
}

impl LinearNormalForm {
    /// The normal form of `ss`, computed on its balanced model ([`StateSpace::balanced`])
    /// with the rows of `T` equilibrated, so that neither the units of the states nor the
    /// plant's frequencies (rows `C A^k` of size `omega^k`) make `T` look singular.
    ///
    /// # Errors
    /// As [`StateSpace::relative_degree`]; [`LinearError::SingularCoordinates`] when `T` is
    /// too ill-conditioned to use (with its rows equilibrated).
    pub fn new(ss: &StateSpace) -> Result<Self, LinearError> {
        // Everything is computed on the balanced model x = diag(d) x~ (exact power-of-two
        // scaling), then T is mapped back: T = T~ diag(d)^-1, T^-1 = diag(d) T~^-1.
        let (bal, d) = ss.balanced();
        Self::mapped_back(&bal, &d)
    }

    /// The normal form of a discrete-time plant: as [`LinearNormalForm::new`], with the
    /// internal coordinates balanced (`balancing_of` of the zero dynamics with their
    /// forcing and output). A plant sampled fast has a tiny `g = C A^(r-1) B` (relative degree
    /// `q` sampled at `dt`: about `dt^q / q!`) and a `Q` whose entries span fifteen decades in
    /// the orthonormal `eta = N x`; the split of such a `Q` (eigenvectors without balancing)
    /// loses as many digits. The form is then anchored at its rest (`eta~ = eta - e y[k]`,
    /// [`rest_gain`](Self::rest_gain) `= 1 / G(1)`), and read on the samples' differences
    /// ([`window_coefficients`](Self::window_coefficients)). The 27 kg / 700 Hz double mass
    /// with a Pade delay sampled at 10 kHz: its own inverse fed through it missed `y_d` by
    /// `7e-8` of a 1 mm move, now `1e-14`, with a rest input of exactly 0.
    ///
    /// # Errors
    /// As [`LinearNormalForm::new`].
    pub fn discrete(ss: &StateSpace) -> Result<Self, LinearError> {
        let (bal, d) = ss.balanced();
        let mut nf = Self::mapped_back(&bal, &d)?;
        nf.balance_internal();
        if nf.r == 0 || nf.m() == 0 {
            return Ok(nf);
        }
        // e = eta* at y = 1: (I - Q) e = R 1 + b.
        let Ok(e) = nf.equilibrium(1.0, true) else {
            return Ok(nf);
        };
        let inverse_gain = inverse_static_gain(&bal, true);
        // eta~ = eta - e y[k]: eta~[k+1] = Q eta~ + (R_0 + Q e) y[k] + .. - e y[k+1]; at rest
        // the forcing's sum (R 1 + b + (Q - I) e) is 0, which the samples' differences carry
        // exactly (`window_coefficients`).
        let qe = &nf.q * &e;
        nf.r_xi.column_mut(0).axpy(1.0, &qe, 1.0);
        if nf.r >= 2 {
            nf.r_xi.column_mut(1).axpy(-1.0, &e, 1.0);
        } else {
            nf.b_top.axpy(-1.0, &e, 1.0);
        }
        nf.u_xi[0] += nf.u_eta.dot(&e);
        nf.shift_coordinates(&e);
        nf.rest_gain = Some(inverse_gain);
        Ok(nf)
    }

    /// The coefficients of the input and of the internal forcing on the samples
    /// `(y[k], .., y[k + r])` in discrete time: `u = c . y + u_eta . eta` with
    /// `c = (u_xi, 1 / g)`, and `eta[k+1] = Q eta[k] + [R | b] y` (`m x (r + 1)`).
    pub fn sample_coefficients(&self) -> (DVector<f64>, DMatrix<f64>) {
        let (r, m) = (self.r, self.m());
        (
            DVector::from_fn(r + 1, |k, _| self.sample_input(k)),
            DMatrix::from_fn(m, r + 1, |i, k| {
                if k < r {
                    self.r_xi[(i, k)]
                } else {
                    self.b_top[i]
                }
            }),
        )
    }

    /// The input's coefficient of the sample `y[k + j]` ([`sample_coefficients`](Self::sample_coefficients)).
    fn sample_input(&self, j: usize) -> f64 {
        if j < self.r {
            self.u_xi[j]
        } else {
            1.0 / self.g
        }
    }

    /// The coefficients of [`sample_coefficients`](Self::sample_coefficients) on the samples'
    /// differences `(y[k], y[k+1] - y[k], .., y[k+r] - y[k])`: the same but for their first
    /// entries (the constant part), the sums of the sample coefficients. For a form anchored
    /// at its rest those are exact: `1 / G(1)` and 0, so that at rest the input is `c / G(1)`
    /// in one product (exactly 0 for an integrating plant, whose rest input would otherwise be
    /// the rounding of terms about `c / g` cancelling: an offset that the plant integrates into
    /// a drift) and the forcing is exactly 0.
    pub fn window_coefficients(&self) -> (DVector<f64>, DMatrix<f64>) {
        let (mut u, mut f) = self.sample_coefficients();
        match self.rest_gain {
            Some(gain) => {
                u[0] = gain;
                f.column_mut(0).fill(0.0);
            }
            None => {
                u[0] = u.sum();
                let sums = f.column_sum();
                f.set_column(0, &sums);
            }
        }
        (u, f)
    }

    /// `u` in discrete time from the samples `w = (y[k], .., y[k + r])` and `eta[k]`, on the
    /// samples' differences ([`window_coefficients`](Self::window_coefficients)).
    pub fn input_from_samples(&self, w: &[f64], eta: &[f64]) -> f64 {
        let r = self.r;
        let constant = self
            .rest_gain
            .unwrap_or_else(|| (0..=r).map(|j| self.sample_input(j)).sum::<f64>());
        let mut u = constant * w[0];
        for (j, v) in w.iter().enumerate().take(r + 1).skip(1) {
            u += self.sample_input(j) * (v - w[0]);
        }
        for (k, v) in eta.iter().enumerate() {
            u += self.u_eta[k] * v;
        }
        u
    }

    /// Balance the internal coordinates: `eta = diag(d) eta~` with `d` the balancing
    /// ([`balancing_of`]) of the zero dynamics `[[Q, [R | b]], [u_eta^T, 0]]` (powers of two,
    /// exact), so that the split of `Q` (its eigenvectors) sees a balanced matrix.
    fn balance_internal(&mut self) {
        let (r, m) = (self.r, self.m());
        if m == 0 {
            return;
        }
        let (_, forcing) = self.sample_coefficients();
        let output = DMatrix::from_fn(1, m, |_, j| self.u_eta[j]);
        let d = balancing_of(&self.q, &forcing, &output);
        for i in 0..m {
            for j in 0..m {
                self.q[(i, j)] *= d[j] / d[i];
            }
            self.r_xi.row_mut(i).unscale_mut(d[i]);
            self.b_top[i] /= d[i];
            self.u_eta[i] *= d[i];
            self.t.row_mut(r + i).unscale_mut(d[i]);
            self.t_inv.column_mut(r + i).scale_mut(d[i]);
        }
    }

    /// The normal form of the balanced model `bal` (`x = diag(d) x~`), with `T` mapped back
    /// to the plant's coordinates.
    fn mapped_back(bal: &StateSpace, d: &DVector<f64>) -> Result<Self, LinearError> {
        let mut nf = Self::balanced(bal)?;
        for j in 0..d.len() {
            nf.t.column_mut(j).unscale_mut(d[j]);
            nf.t_inv.row_mut(j).scale_mut(d[j]);
        }
        Ok(nf)
    }

    /// The normal form of a continuous-time plant, anchored at its rest: as
    /// [`LinearNormalForm::new`], then (for `r >= 1`) the internal coordinates are shifted by
    /// the rest manifold, `eta = N x - e y` with `e = -Q^{-1} R_1` (`R_1` the column of `R`
    /// that multiplies `y`), so that the plant at rest at any constant output `y = c` has
    /// `eta = 0` exactly (`R_1 = 0` in the new coordinates) and the input there is `c / G(0)`,
    /// one product: exactly 0 for a plant with a pole at `s = 0` (a rigid body, an
    /// integrator), whose rest input would otherwise be the rounding of two large terms
    /// cancelling. A zero at `s = 0` (`Q` singular, no rest) leaves the form as it is.
    ///
    /// # Errors
    /// As [`LinearNormalForm::new`].
    pub fn continuous(ss: &StateSpace) -> Result<Self, LinearError> {
        let (bal, d) = ss.balanced();
        let mut nf = Self::mapped_back(&bal, &d)?;
        if nf.r == 0 || nf.m() == 0 {
            return Ok(nf);
        }
        // e = eta* at y = 1 (for r >= 1: -Q^-1 R_1).
        let Ok(e) = nf.equilibrium(1.0, false) else {
            return Ok(nf);
        };
        let inverse_gain = inverse_static_gain(&bal, false);
        let r = nf.r;
        // eta~ = eta - e xi_1: eta~' = Q eta~ + (R_1 + Q e) xi_1 + .. - e xi_1'.
        nf.r_xi.column_mut(0).fill(0.0);
        if r >= 2 {
            nf.r_xi.column_mut(1).axpy(-1.0, &e, 1.0);
        } else {
            nf.b_top.axpy(-1.0, &e, 1.0);
        }
        // u = .. + u_eta . eta = .. + u_eta . eta~ + (u_eta . e) xi_1: at rest c / G(0).
        nf.u_xi[0] = inverse_gain;
        nf.shift_coordinates(&e);
        nf.rest_gain = Some(inverse_gain);
        Ok(nf)
    }

    /// `T` and `T^{-1}` for the internal coordinates `eta~ = eta - e xi_1`.
    fn shift_coordinates(&mut self, e: &DVector<f64>) {
        let (r, m) = (self.r, self.m());
        let n = self.t.ncols();
        for i in 0..m {
            for j in 0..n {
                self.t[(r + i, j)] -= e[i] * self.t[(0, j)];
            }
        }
        // x = T^-1 (xi, eta~ + e xi_1): column 0 of T^-1 gains T^-1_eta e.
        let shift = self.t_inv.columns(r, m) * e;
        self.t_inv.column_mut(0).axpy(1.0, &shift, 1.0);
    }

    /// The normal form of a model already balanced.
    fn balanced(ss: &StateSpace) -> Result<Self, LinearError> {
        let r = ss.markov_degree()?;
        let n = ss.n();
        let m = n - r;
        let a = ss.a();
        let b = ss.b();
        let (t, g, row_r) = if r == 0 {
            (DMatrix::identity(n, n), ss.d(), ss.c().clone())
        } else {
            // V = [B, C^T, (C A)^T, .., (C A^(r-2))^T], each column normalised; the last
            // n - r columns of the Q of [V | I] are orthonormal and orthogonal to V.
            let mut v = DMatrix::<f64>::zeros(n, r + n);
            v.set_column(0, &b.normalize());
            for k in 0..r - 1 {
                v.set_column(k + 1, &ss.c_a_pow(k).normalize());
            }
            for i in 0..n {
                v[(i, r + i)] = 1.0;
            }
            let q = v.qr().q();
            let mut t = DMatrix::<f64>::zeros(n, n);
            for k in 0..r {
                t.set_row(k, &ss.c_a_pow(k).transpose());
            }
            for i in 0..m {
                t.set_row(r + i, &q.column(r + i).transpose());
            }
            let g = ss.c_a_pow(r - 1).dot(b);
            (t, g, ss.c_a_pow(r))
        };
        // The rows C A^k grow like (the plant's frequency)^k: T is judged and inverted with
        // its rows equilibrated (T = S T_e, S = diag of the row norms), which the scaling of
        // xi does not change.
        let t_inv = equilibrated_inverse(&t)?;
        let n_rows = t.rows(r, m).into_owned();
        // M = A - B row_r / g; N M T^{-1} = [R | Q].
        let mm = a - b * row_r.transpose() / g;
        let nm = &n_rows * mm * &t_inv;
        let r_xi = nm.columns(0, r).into_owned();
        let q = nm.columns(r, m).into_owned();
        let b_top = &n_rows * b / g;
        let u_all = -(t_inv.tr_mul(&row_r)) / g;
        // A gain at the edge of the floating-point range (C B = 5e-324): its inverse 1/g, or
        // the inverse's matrices, overflow; refused rather than inverted into inf and NaN.
        let finite = |m: &DMatrix<f64>| m.iter().all(|v| v.is_finite());
        if !((1.0 / g).is_finite()
            && finite(&q)
            && finite(&r_xi)
            && b_top.iter().all(|v| v.is_finite())
            && u_all.iter().all(|v| v.is_finite()))
        {
            return Err(LinearError::GainOutOfRange { gain: g });
        }
        Ok(Self {
            r,
            g,
            q,
            r_xi,
            b_top,
            u_xi: u_all.rows(0, r).into_owned(),
            u_eta: u_all.rows(r, m).into_owned(),
            t,
            t_inv,
            rest_gain: None,
        })
    }

    /// The transmission zeros: the eigenvalues of `Q`, sorted by real part (none for `m = 0`).
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn zeros(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        if self.m() == 0 {
            return Ok(Vec::new());
        }
        let mut z = eigenvalues(&self.q).map_err(LinearError::Eigen)?;
        sort_eigenvalues(&mut z);
        Ok(z)
    }

    /// The internal dimension `m = n - r`.
    pub fn m(&self) -> usize {
        self.q.nrows()
    }

    /// The internal equilibrium at the constant output `y = c`:
    /// `eta* = -Q^{-1} (R xi* + b y^(r)*)` with `xi* = (c, 0, ..)` (`y^(r)* = c` for `r = 0`,
    /// else 0; in discrete time every sample is `c`: `xi* = (c, .., c)`).
    ///
    /// # Errors
    /// [`LinearError::ZeroAtRest`] when `Q` is singular (a zero at `s = 0`, or `z = 1`).
    pub fn equilibrium(&self, c: f64, discrete: bool) -> Result<DVector<f64>, LinearError> {
        if self.m() == 0 || self.rest_gain.is_some() {
            // No zeros: no internal state; anchored at rest: eta = 0 at every rest.
            return Ok(DVector::zeros(self.m()));
        }
        let xi = self.rest_xi(c, discrete);
        let top = if self.r == 0 || discrete { c } else { 0.0 };
        let (q, rhs) = if discrete {
            // eta = Q eta + R xi + b y  =>  (I - Q) eta = R xi + b y.
            (
                DMatrix::identity(self.m(), self.m()) - &self.q,
                &self.r_xi * &xi + &self.b_top * top,
            )
        } else {
            (-self.q.clone(), &self.r_xi * &xi + &self.b_top * top)
        };
        // A zero at rest to rounding (s = -2e-170 on a plant whose scale is 1e-154) leaves Q
        // invertible in floating point, with an equilibrium that overflows: refused as what
        // it is, never carried into the inverse as inf and NaN.
        q.lu()
            .solve(&rhs)
            .filter(|eta| eta.iter().all(|v| v.is_finite()))
            .ok_or(LinearError::ZeroAtRest { discrete })
    }

    /// `xi` at rest at `y = c`.
    pub fn rest_xi(&self, c: f64, discrete: bool) -> DVector<f64> {
        DVector::from_fn(self.r, |k, _| if k == 0 || discrete { c } else { 0.0 })
    }

    /// `u` at `(xi, eta, y^(r))`.
    #[inline]
    pub fn input(&self, xi: &[f64], eta: &[f64], top: f64) -> f64 {
        let mut u = top / self.g;
        for (k, v) in xi.iter().enumerate() {
            u += self.u_xi[k] * v;
        }
        for (k, v) in eta.iter().enumerate() {
            u += self.u_eta[k] * v;
        }
        u
    }

    /// The plant state `x = T^{-1} (xi, eta)`.
    pub fn state(&self, xi: &[f64], eta: &[f64]) -> DVector<f64> {
        let n = self.t_inv.nrows();
        DVector::from_fn(n, |i, _| {
            let mut s = 0.0;
            for (k, v) in xi.iter().chain(eta).enumerate() {
                s += self.t_inv[(i, k)] * v;
            }
            s
        })
    }
}

/// `1 / G(0)` (continuous) or `1 / G(1)` (`discrete`) of the balanced model `bal`, from the
/// LU of `A` (or `I - A`; exact pivots where a companion or modal form's rigid body or
/// integrator makes it exactly singular): 0 when `G` is infinite there.
fn inverse_static_gain(bal: &StateSpace, discrete: bool) -> f64 {
    let n = bal.n();
    let a = if discrete {
        DMatrix::identity(n, n) - bal.a()
    } else {
        -bal.a()
    };
    match a.lu().solve(bal.b()) {
        Some(x) => {
            let g = bal.d() + bal.c().dot(&x);
            if g.is_finite() && g != 0.0 {
                1.0 / g
            } else {
                0.0
            }
        }
        None => 0.0,
    }
}

/// `T^{-1}`, `T` judged and inverted with its rows equilibrated (`T = S T_e`, `S` the
/// diagonal of the row norms): the rows `C A^k` grow like the plant's frequency to the `k`,
/// which the scaling of `xi` does not change.
///
/// # Errors
/// [`LinearError::SingularCoordinates`] when `T_e`'s condition number is not below
/// `MAX_CONDITION` (1e12).
pub(crate) fn equilibrated_inverse(t: &DMatrix<f64>) -> Result<DMatrix<f64>, LinearError> {
    let n = t.nrows();
    let s: Vec<f64> = (0..n)
        .map(|i| {
            let norm = t.row(i).norm();
            if norm > 0.0 {
                norm
            } else {
                1.0
            }
        })
        .collect();
    let t_e = DMatrix::from_fn(n, n, |i, j| t[(i, j)] / s[i]);
    let condition = condition_number(&t_e);
    let mut t_inv = match t_e.try_inverse() {
        Some(inv) if condition.is_finite() && condition < MAX_CONDITION => inv,
        _ => return Err(LinearError::SingularCoordinates { condition }),
    };
    for (k, sk) in s.iter().enumerate() {
        t_inv.column_mut(k).unscale_mut(*sk);
    }
    Ok(t_inv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plants::linear::DiscretePlant;

    #[test]
    fn the_anchored_form_rests_at_zero_with_the_static_input() {
        // G = (1 - s)/((s+1)(s+2)(s+3)): G(0) = 1/6, rest input 6 c; and the mass with a
        // right-half-plane zero (1 - s)/(s^2 (s + 1)): G(0) infinite, rest input 0.
        for (den, inverse_gain) in [
            (vec![1.0, 6.0, 11.0, 6.0], 6.0),
            (vec![1.0, 1.0, 0.0, 0.0], 0.0),
        ] {
            let ss = StateSpace::from_tf(&[-1.0, 1.0], &den).unwrap();
            let plain = LinearNormalForm::new(&ss).unwrap();
            let nf = LinearNormalForm::continuous(&ss).unwrap();
            let c = 0.37;
            let eta = nf.equilibrium(c, false).unwrap();
            assert!(eta.iter().all(|v| *v == 0.0), "{eta}");
            let u = nf.input(nf.rest_xi(c, false).as_slice(), eta.as_slice(), 0.0);
            assert!((u - inverse_gain * c).abs() <= 1e-15, "{u}");
            if inverse_gain == 0.0 {
                assert_eq!(u, 0.0);
            }
            // The same zeros, the same plant state at rest, T T^-1 = I.
            assert_eq!(nf.q, plain.q);
            let x = nf.state(nf.rest_xi(c, false).as_slice(), eta.as_slice());
            let eta_plain = plain.equilibrium(c, false).unwrap();
            let x_plain = plain.state(plain.rest_xi(c, false).as_slice(), eta_plain.as_slice());
            assert!(
                (&x - &x_plain).amax() <= 1e-14 * x_plain.amax().max(1.0),
                "{x} {x_plain}"
            );
            let eye = &nf.t * &nf.t_inv;
            assert!((eye - DMatrix::identity(3, 3)).amax() < 1e-13);
        }
    }

    #[test]
    fn the_discrete_form_rests_at_zero_with_the_static_input() {
        // (z + 0.4)/((z - 0.2)(z - 0.5)): G(1) = 1.4 / 0.4 = 3.5 (delay 1); the same with one
        // more sample of delay (delay 2); and issue 22's (z - 1.5)(z + 0.4)/((z - 1)^2 (z - 0.5)):
        // G(1) infinite, rest input 0.
        for (num, den, inverse_gain) in [
            (vec![1.0, 0.4], vec![1.0, -0.7, 0.1], 1.0 / 3.5),
            (vec![1.0, 0.4], vec![1.0, -0.7, 0.1, 0.0], 1.0 / 3.5),
            (vec![1.0, -1.1, -0.6], vec![1.0, -2.5, 2.0, -0.5], 0.0),
        ] {
            let ss = StateSpace::from_tf(&num, &den).unwrap();
            let plain = LinearNormalForm::new(&ss).unwrap();
            let nf = LinearNormalForm::discrete(&ss).unwrap();
            let r = nf.r;
            let gain = nf.rest_gain.expect("anchored");
            assert!((gain - inverse_gain).abs() <= 1e-15, "{gain}");
            if inverse_gain == 0.0 {
                assert_eq!(gain, 0.0);
            }
            let (u, f) = nf.window_coefficients();
            assert!((u[0] - inverse_gain).abs() <= 1e-15, "{u}");
            assert!(f.column(0).iter().all(|v| *v == 0.0), "{f}");
            let eta = nf.equilibrium(0.37, true).unwrap();
            assert!(eta.iter().all(|v| *v == 0.0));
            let rest = vec![0.37; r + 1];
            let u_rest = nf.input_from_samples(&rest, eta.as_slice());
            assert_eq!(u_rest, 0.37 * gain);
            // The same zeros; the same input and plant state as the plain form at any state
            // (the anchoring and the balancing change coordinates only).
            let mut zp = plain.zeros().unwrap();
            let mut za = nf.zeros().unwrap();
            zp.sort_by(|a, b| a.re.total_cmp(&b.re));
            za.sort_by(|a, b| a.re.total_cmp(&b.re));
            for (a, b) in zp.iter().zip(&za) {
                assert!((a.re - b.re).abs() < 1e-12 && (a.im - b.im).abs() < 1e-12);
            }
            let x = DVector::from_fn(ss.n(), |i, _| 0.3 - 0.7 * i as f64);
            let top = 0.2 + 0.5 * r as f64;
            let xi_eta_plain = &plain.t * &x;
            let xi_eta = &nf.t * &x;
            // Consistent samples: the plant's own xi = (C x, C A x, ..) is the same in both.
            assert!((xi_eta.rows(0, r) - xi_eta_plain.rows(0, r)).amax() < 1e-14);
            let mut w_plain = xi_eta_plain.rows(0, r).iter().copied().collect::<Vec<_>>();
            w_plain.push(top);
            let u_plain = plain.input(&w_plain[..r], &xi_eta_plain.as_slice()[r..], top);
            let u_new = nf.input_from_samples(&w_plain, &xi_eta.as_slice()[r..]);
            assert!(
                (u_plain - u_new).abs() <= 1e-12 * u_plain.abs().max(1.0),
                "{u_plain} {u_new}"
            );
            let back = nf.state(&w_plain[..r], &xi_eta.as_slice()[r..]);
            assert!((&back - &x).amax() < 1e-13, "{back} {x}");
        }
    }

    #[test]
    fn a_gain_whose_inverse_overflows_is_refused_by_value() {
        // y[k+1] = 5e-324 u[k] (found by hypothesis): 1/g = inf, so u_d would be inf and NaN.
        let tiny = StateSpace::from_rows(&[vec![0.0]], &[1.0], &[5e-324], 0.0).unwrap();
        let e = DiscretePlant::new(tiny.clone(), 1.0).unwrap_err();
        assert_eq!(e, LinearError::GainOutOfRange { gain: 5e-324 });
        assert!(e.to_string().contains("= 5e-324"), "{e}");
        assert!(matches!(
            LinearNormalForm::new(&tiny),
            Err(LinearError::GainOutOfRange { .. })
        ));
        // A small gain whose inverse is finite is a plant like any other: 1/g = 1e300.
        let small = StateSpace::from_rows(&[vec![-1.0]], &[1.0], &[1e-300], 0.0).unwrap();
        let nf = LinearNormalForm::new(&small).unwrap();
        assert_eq!(nf.r, 1);
        assert!((nf.g - 1e-300).abs() < 1e-314, "{}", nf.g);
    }
}
