//! The normal form of a square linear plant with a vector relative degree, the same algebra
//! in continuous and discrete time (Isidori, ch. 5; Devasia, Chen & Paden 1996).
//!
//! With the relative degrees `(r_1, .., r_m)` and the decoupling matrix `D*` (row `i`:
//! `c_i A^(r_i - 1) B`, or row `i` of `D` for `r_i = 0`), the coordinates are
//! `xi = (c_1 x, .., c_1 A^(r_1 - 1) x, .., c_m x, .., c_m A^(r_m - 1) x)` (each output and its
//! first `r_i - 1` derivatives, or its next samples; size `sum r_i`) and `eta = N x`, where the
//! rows of `N` are an orthonormal basis of the vectors orthogonal to the columns `i` of
//! `B D*^{-1}` with `r_i >= 1` and to the rows `c_i A^k`, `k <= r_i - 2`. Then `T = [xi; N]` is
//! invertible (the block triangle `[[Gram, 0], [*, I]]` of `xi`'s rows against those
//! vectors), and with `y^(r) = (y_1^(r_1), .., y_m^(r_m)) = C* x + D* u`,
//!
//! ```text
//! u    = D*^{-1} (y^(r) - C* x)
//! eta' = N (A - B D*^{-1} C*) T^{-1} (xi, eta) + N B D*^{-1} y^(r) = Q eta + R xi + b y^(r)
//! ```
//!
//! The eigenvalues of `Q` are the transmission zeros (of a minimal realisation); `b` has
//! nonzero columns only for outputs with `r_i = 0`.

use nalgebra::{DMatrix, DVector};

use super::super::normal_form::equilibrated_inverse;
use super::super::LinearError;
use super::state_space::{equilibrated_condition, MimoStateSpace, MAX_DECOUPLING_CONDITION};
use crate::linalg::split::{eigenvalues, Eigenvalue};

/// The normal form of a [`MimoStateSpace`]: `u = D*^{-1} (y^(r) - C* x)`, `eta' = Q eta + R xi + b y^(r)` (see [`mimo`](super)).
#[derive(Debug, Clone, PartialEq)]
pub struct MimoNormalForm {
    /// The relative degrees `(r_1, .., r_m)`.
    pub r: Vec<usize>,
    /// Where each output's block starts in `xi` (`offsets[i] = r_1 + .. + r_(i-1)`).
    pub offsets: Vec<usize>,
    /// The decoupling matrix `D*`.
    pub decoupling: DMatrix<f64>,
    /// `T`: `(xi, eta) = T x`.
    pub t: DMatrix<f64>,
    /// `T^{-1}`.
    pub t_inv: DMatrix<f64>,
    /// `Q` (`nw x nw`, `nw = n - sum r_i`): its eigenvalues are the zeros.
    pub q: DMatrix<f64>,
    /// `R` (`nw x sum r_i`).
    pub r_xi: DMatrix<f64>,
    /// `b = N B D*^{-1}` (`nw x m`).
    pub b_top: DMatrix<f64>,
    /// `u = u_xi xi + u_eta eta + u_top y^(r)`: the `xi` part (`m x sum r_i`).
    pub u_xi: DMatrix<f64>,
    /// The `eta` part (`m x nw`).
    pub u_eta: DMatrix<f64>,
    /// `D*^{-1}`.
    pub u_top: DMatrix<f64>,
}

impl MimoNormalForm {
    /// The normal form of `ss`, computed on its balanced model with the rows of `T`
    /// equilibrated (as the SISO [`LinearNormalForm`](super::super::LinearNormalForm)).
    ///
    /// # Errors
    /// As [`MimoStateSpace::relative_degrees`]; [`LinearError::SingularDecoupling`] when the
    /// decoupling matrix is singular (no vector relative degree);
    /// [`LinearError::SingularCoordinates`] when `T` is too ill-conditioned;
    /// [`LinearError::GainOutOfRange`] when the inverse overflows.
    pub fn new(ss: &MimoStateSpace) -> Result<Self, LinearError> {
        let (bal, d) = ss.balanced();
        let mut nf = Self::balanced(&bal)?;
        for j in 0..d.len() {
            nf.t.column_mut(j).unscale_mut(d[j]);
            nf.t_inv.row_mut(j).scale_mut(d[j]);
        }
        Ok(nf)
    }

    fn balanced(ss: &MimoStateSpace) -> Result<Self, LinearError> {
        let r = ss.markov_degrees()?;
        let n = ss.n();
        let m = ss.m();
        let sum: usize = r.iter().sum();
        if sum > n {
            // Cannot happen for a model whose degrees came from its Markov parameters with a
            // nonsingular decoupling matrix; checked below, this only guards the sizes.
            return Err(LinearError::SingularCoordinates {
                condition: f64::INFINITY,
            });
        }
        let nw = n - sum;
        let dstar = ss.decoupling(&r);
        let condition = equilibrated_condition(&dstar);
        let u_top = match dstar.clone().try_inverse() {
            Some(inv) if condition.is_finite() && condition < MAX_DECOUPLING_CONDITION => inv,
            _ => {
                return Err(LinearError::SingularDecoupling {
                    condition,
                    degrees: r.clone(),
                })
            }
        };
        let mut offsets = Vec::with_capacity(m);
        let mut t = DMatrix::<f64>::zeros(n, n);
        let mut c_star = DMatrix::<f64>::zeros(m, n);
        let mut row = 0;
        for (i, &ri) in r.iter().enumerate() {
            offsets.push(row);
            for k in 0..ri {
                t.set_row(row, &ss.c_a_pow(i, k).transpose());
                row += 1;
            }
            c_star.set_row(i, &ss.c_a_pow(i, ri).transpose());
        }
        // V: the columns i of B D*^-1 with r_i >= 1 and the rows c_i A^k, k <= r_i - 2, each
        // normalised; the columns of the Q of [V | I] after V's are orthonormal and orthogonal
        // to V.
        let bd = ss.b() * &u_top;
        let mut v: Vec<DVector<f64>> = Vec::with_capacity(sum);
        for (i, &ri) in r.iter().enumerate() {
            if ri >= 1 {
                v.push(bd.column(i).normalize());
            }
            for k in 0..ri.saturating_sub(1) {
                v.push(ss.c_a_pow(i, k).normalize());
            }
        }
        let nv = v.len();
        let mut vi = DMatrix::<f64>::zeros(n, nv + n);
        for (j, col) in v.iter().enumerate() {
            vi.set_column(j, col);
        }
        for i in 0..n {
            vi[(i, nv + i)] = 1.0;
        }
        let qmat = vi.qr().q();
        for i in 0..nw {
            t.set_row(sum + i, &qmat.column(nv + i).transpose());
        }
        let t_inv = equilibrated_inverse(&t)?;
        let n_rows = t.rows(sum, nw).into_owned();
        let mm = ss.a() - &bd * &c_star;
        let nm = &n_rows * mm * &t_inv;
        let r_xi = nm.columns(0, sum).into_owned();
        let q = nm.columns(sum, nw).into_owned();
        let b_top = &n_rows * &bd;
        let u_all = -(&u_top * &c_star * &t_inv);
        let finite = |m: &DMatrix<f64>| m.iter().all(|v| v.is_finite());
        if !(finite(&u_top) && finite(&q) && finite(&r_xi) && finite(&b_top) && finite(&u_all)) {
            return Err(LinearError::GainOutOfRange { gain: dstar.amax() });
        }
        Ok(Self {
            r,
            offsets,
            decoupling: dstar,
            u_xi: u_all.columns(0, sum).into_owned(),
            u_eta: u_all.columns(sum, nw).into_owned(),
            u_top,
            q,
            r_xi,
            b_top,
            t,
            t_inv,
        })
    }

    /// The number of inputs and outputs `m`.
    pub fn m(&self) -> usize {
        self.r.len()
    }

    /// The size of `xi`, `sum r_i`.
    pub fn xi_dim(&self) -> usize {
        self.r.iter().sum()
    }

    /// The internal dimension `nw = n - sum r_i`.
    pub fn internal_dim(&self) -> usize {
        self.q.nrows()
    }

    /// The transmission zeros: the eigenvalues of `Q`, sorted by real part.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn zeros(&self) -> Result<Vec<Eigenvalue>, LinearError> {
        if self.internal_dim() == 0 {
            return Ok(Vec::new());
        }
        let mut z = eigenvalues(&self.q).map_err(LinearError::Eigen)?;
        super::super::state_space::sort_eigenvalues(&mut z);
        Ok(z)
    }

    /// `(xi, y^(r))` with every output at rest at `c[i]`: in continuous time each output's
    /// first entry is `c_i` and its derivatives zero (`y_i^(0) = c_i` for `r_i = 0`); in
    /// discrete time every sample is `c_i`.
    pub fn rest(&self, c: &[f64], discrete: bool) -> (DVector<f64>, DVector<f64>) {
        let mut xi = DVector::zeros(self.xi_dim());
        let mut top = DVector::zeros(self.m());
        for (i, &ri) in self.r.iter().enumerate() {
            for k in 0..ri {
                if k == 0 || discrete {
                    xi[self.offsets[i] + k] = c[i];
                }
            }
            if ri == 0 || discrete {
                top[i] = c[i];
            }
        }
        (xi, top)
    }

    /// The forcing `R xi + b y^(r)` of `eta`.
    pub fn forcing(&self, xi: &DVector<f64>, top: &DVector<f64>) -> DVector<f64> {
        &self.r_xi * xi + &self.b_top * top
    }

    /// `u = u_xi xi + u_eta eta + u_top y^(r)`.
    pub fn input(&self, xi: &DVector<f64>, eta: &DVector<f64>, top: &DVector<f64>) -> DVector<f64> {
        &self.u_xi * xi + &self.u_eta * eta + &self.u_top * top
    }

    /// The plant state `x = T^{-1} (xi, eta)`.
    pub fn state(&self, xi: &DVector<f64>, eta: &DVector<f64>) -> DVector<f64> {
        let s = self.xi_dim();
        self.t_inv.columns(0, s) * xi + self.t_inv.columns(s, self.internal_dim()) * eta
    }

    /// The internal equilibrium at the outputs `c`: `eta* = -Q^{-1} (R xi* + b y^(r)*)`
    /// (`(I - Q)^{-1}` in discrete time).
    ///
    /// # Errors
    /// [`LinearError::ZeroAtRest`] when `Q` (or `I - Q`) is singular.
    pub fn equilibrium(&self, c: &[f64], discrete: bool) -> Result<DVector<f64>, LinearError> {
        let nw = self.internal_dim();
        if nw == 0 {
            return Ok(DVector::zeros(0));
        }
        let (xi, top) = self.rest(c, discrete);
        let f = self.forcing(&xi, &top);
        let q = if discrete {
            DMatrix::identity(nw, nw) - &self.q
        } else {
            -self.q.clone()
        };
        // (A zero at rest to rounding: an equilibrium that overflows is refused, as SISO.)
        q.lu()
            .solve(&f)
            .filter(|eta| eta.iter().all(|v| v.is_finite()))
            .ok_or(LinearError::ZeroAtRest { discrete })
    }
}
