//! Forward dynamics (5)/(7), the inverse map (15)-(16)/(22), energy and relative degree.
//!
//! Everything is written once, generic over [`Scalar`], so that the same code gives values on
//! `f64` and exact derivatives on dual numbers.

use nalgebra::{SMatrix, SVector};
use num_dual::Dual64;

use super::{ModelError, Parameters, Variant, NQ, NW, NX};
use crate::linalg::{solve_dense, Scalar};

/// The desired output and its first two derivatives at one instant: `(y_d, y_d', y_d'')`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OutputDerivatives {
    /// `y_d`.
    pub y: f64,
    /// `y_d'`.
    pub dy: f64,
    /// `y_d''`.
    pub ddy: f64,
}

impl OutputDerivatives {
    /// A constant output `y = c`.
    pub fn constant(c: f64) -> Self {
        Self {
            y: c,
            dy: 0.0,
            ddy: 0.0,
        }
    }
}

/// The relative degree of the output, computed from the model (equations (9)-(10)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelativeDegree {
    /// The order `r` of the first output derivative that depends on `u`.
    pub order: usize,
    /// `d(y^(r))/du`, which is `1/I_p` for this robot (equation (10)).
    pub decoupling: f64,
    /// Largest relative spread of `d(y^(r))/du` over the sampled states (0 when it is constant).
    pub spread: f64,
}

/// The robot: validated parameters and the model variant. Cheap to copy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Robot {
    params: Parameters,
    variant: Variant,
}

impl Default for Robot {
    /// Table 1 with the printed model.
    fn default() -> Self {
        Self {
            params: Parameters::default(),
            variant: Variant::Printed,
        }
    }
}

#[inline]
fn c<T: Scalar>(v: f64) -> T {
    T::from(v)
}

impl Robot {
    /// A robot with validated parameters.
    ///
    /// # Errors
    /// [`ModelError`] from [`Parameters::validate`].
    pub fn new(params: Parameters, variant: Variant) -> Result<Self, ModelError> {
        params.validate()?;
        Ok(Self { params, variant })
    }

    /// The parameters.
    pub fn params(&self) -> &Parameters {
        &self.params
    }

    /// The model variant.
    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// Inertia matrix `M1(psi)` of (5); depends on `theta_l` only.
    #[inline]
    pub fn mass_matrix<T: Scalar>(&self, theta_l: T) -> [[T; NQ]; NQ] {
        self.mass_matrix_sc(theta_l.sin_cos())
    }

    /// [`Robot::mass_matrix`] from `(sin theta_l, cos theta_l)`.
    #[inline]
    fn mass_matrix_sc<T: Scalar>(&self, (s, co): (T, T)) -> [[T; NQ]; NQ] {
        let p = &self.params;
        let mr = p.mass_link * p.r;
        let z = c::<T>(0.0);
        let mm = c::<T>(p.mass_total);
        [
            [mm, z, -s * mr, z, z],
            [z, mm, co * mr, z, z],
            [-s * mr, co * mr, c(p.i_l), z, z],
            [z, z, z, c(p.i_r), z],
            [z, z, z, z, c(p.i_p)],
        ]
    }

    /// Everything in (5) but the inertia term: `H(psi, psi') + M2 psi' + M3 psi`.
    #[inline]
    pub fn bias<T: Scalar>(&self, psi: &[T; NQ], dpsi: &[T; NQ]) -> [T; NQ] {
        self.bias_sc(psi, dpsi, psi[2].sin_cos())
    }

    /// [`Robot::bias`] from `(sin theta_l, cos theta_l)`.
    #[inline]
    fn bias_sc<T: Scalar>(&self, psi: &[T; NQ], dpsi: &[T; NQ], (s, co): (T, T)) -> [T; NQ] {
        let p = &self.params;
        let mr = p.mass_link * p.r;
        let [xp, yp, _, tr, tp] = *psi;
        let tl = psi[2];
        let [dxp, dyp, dtl, dtr, dtp] = *dpsi;
        let dtl2 = dtl * dtl;
        let link_rel = (dtl - dtr) * p.b3 + (tl - tr) * p.k3;
        let rotor_plat = (dtr - dtp) * p.b4;
        let mut link = link_rel;
        if self.variant == Variant::Printed {
            link -= dtl * (dxp * co + dyp * s) * mr;
        }
        [
            -(dtl2 * co) * mr + dxp * p.b1 + xp * p.k1,
            -(dtl2 * s) * mr + dyp * p.b1 + yp * p.k1,
            link,
            -link_rel + rotor_plat,
            dtp * p.b2 + tp * p.k2 - rotor_plat,
        ]
    }

    /// Torque distribution `D` of (5).
    pub const D: [f64; NQ] = [0.0, 0.0, 0.0, 1.0, -1.0];

    /// Forward dynamics (7): `psi'' = M1^{-1} (D u - H - M2 psi' - M3 psi)`.
    ///
    /// # Errors
    /// [`ModelError::Singular`] if the inertia matrix is singular (impossible for validated
    /// parameters).
    #[inline]
    pub fn accelerations<T: Scalar>(
        &self,
        psi: &[T; NQ],
        dpsi: &[T; NQ],
        u: T,
    ) -> Result<[T; NQ], ModelError> {
        let sc = psi[2].sin_cos();
        let b = self.bias_sc(psi, dpsi, sc);
        let m1 = self.mass_matrix_sc(sc);
        let mut rhs = [c::<T>(0.0); NQ];
        for i in 0..NQ {
            rhs[i] = u * Self::D[i] - b[i];
        }
        // M1 = blockdiag(B, I_r, I_p): a 3x3 solve and two divisions.
        let q = solve_spd3(&m1, [rhs[0], rhs[1], rhs[2]]).ok_or(ModelError::Singular {
            what: "inertia",
            theta_l: psi[2].re(),
        })?;
        Ok([q[0], q[1], q[2], rhs[3] / m1[3][3], rhs[4] / m1[4][4]])
    }

    /// [`Robot::accelerations`] by the general 5x5 elimination (no structure used): the
    /// reference the structured solve is tested against.
    ///
    /// # Errors
    /// As [`Robot::accelerations`].
    pub fn accelerations_dense<T: Scalar>(
        &self,
        psi: &[T; NQ],
        dpsi: &[T; NQ],
        u: T,
    ) -> Result<[T; NQ], ModelError> {
        let b = self.bias(psi, dpsi);
        let mut rhs = [c::<T>(0.0); NQ];
        for i in 0..NQ {
            rhs[i] = u * Self::D[i] - b[i];
        }
        solve_dense(self.mass_matrix(psi[2]), rhs).ok_or(ModelError::Singular {
            what: "inertia",
            theta_l: psi[2].re(),
        })
    }

    /// Ten-state right-hand side `x' = f(x, u)` of (7) on `f64`.
    ///
    /// # Errors
    /// As [`Robot::accelerations`].
    #[inline]
    pub fn rhs(&self, x: &SVector<f64, NX>, u: f64) -> Result<SVector<f64, NX>, ModelError> {
        let psi = [x[0], x[1], x[2], x[3], x[4]];
        let dpsi = [x[5], x[6], x[7], x[8], x[9]];
        let a = self.accelerations(&psi, &dpsi, u)?;
        Ok(SVector::<f64, NX>::from([
            dpsi[0], dpsi[1], dpsi[2], dpsi[3], dpsi[4], a[0], a[1], a[2], a[3], a[4],
        ]))
    }

    /// Output (6)/(8): `y = theta_l - theta_p`.
    #[inline]
    pub fn output(x: &SVector<f64, NX>) -> f64 {
        x[2] - x[4]
    }

    /// Kinetic energy `T` of (1).
    pub fn kinetic_energy(&self, x: &SVector<f64, NX>) -> f64 {
        let p = &self.params;
        let (dxp, dyp, dtl, dtr, dtp) = (x[5], x[6], x[7], x[8], x[9]);
        let (s, co) = x[2].sin_cos();
        0.5 * p.mass_total * (dxp * dxp + dyp * dyp)
            + p.mass_link * p.r * dtl * (-dxp * s + dyp * co)
            + 0.5 * p.i_l * dtl * dtl
            + 0.5 * p.i_r * dtr * dtr
            + 0.5 * p.i_p * dtp * dtp
    }

    /// Potential energy `P` of (2).
    pub fn potential_energy(&self, x: &SVector<f64, NX>) -> f64 {
        let p = &self.params;
        let lr = x[2] - x[3];
        0.5 * p.k1 * (x[0] * x[0] + x[1] * x[1]) + 0.5 * p.k2 * x[4] * x[4] + 0.5 * p.k3 * lr * lr
    }

    /// Total energy `T + P`.
    pub fn energy(&self, x: &SVector<f64, NX>) -> f64 {
        self.kinetic_energy(x) + self.potential_energy(x)
    }

    /// The inverse map: given `w = (eta, eta')` and `(y_d, y_d', y_d'')`, solve (4) with the
    /// constraint `theta_l'' - theta_p'' = y_d''` for the internal accelerations `eta''` and the
    /// input `u`. This is `p(.)` of (16) and `u` of (15)/(22).
    ///
    /// With `psi'' = E eta'' + e y_d''` (from (21)), (5) becomes `[M1 E, -D] (eta'', u) = -b - M1 e y_d''`.
    ///
    /// # Errors
    /// [`ModelError::Singular`] if the 5x5 system is singular (impossible for validated
    /// parameters: its determinant is `det(M1) / I_p` times a nonzero constant).
    #[inline(always)] // see `reference_rhs`
    pub fn inverse<T: Scalar>(
        &self,
        w: &[T; NW],
        yd: &OutputDerivatives,
    ) -> Result<([T; 4], T), ModelError> {
        let (psi, dpsi) = psi_of_normal(w, yd);
        let tl = psi[2];
        let sc = tl.sin_cos();
        let m1 = self.mass_matrix_sc(sc);
        let b = self.bias_sc(&psi, &dpsi, sc);
        // M1 = blockdiag(B, I_r, I_p) and D = (0, 0, 0, D3, D4): the first three rows of (5)
        // give (x_p'', y_p'', theta_l'') with theta_l'' = eta4'' + y_d'' (eta4 = theta_p);
        // the platform row then gives u, the rotor row theta_r'' = theta_l'' - eta3''.
        let q = solve_spd3(&m1, [-b[0], -b[1], -b[2]]).ok_or(ModelError::Singular {
            what: "inverse",
            theta_l: tl.re(),
        })?;
        let tp_dd = q[2] - yd.ddy;
        let u = (m1[4][4] * tp_dd + b[4]) / Self::D[4];
        let tr_dd = (u * Self::D[3] - b[3]) / m1[3][3];
        Ok(([q[0], q[1], q[2] - tr_dd, tp_dd], u))
    }

    /// [`Robot::inverse`] by the general 5x5 elimination of `[M1 E, -D] (eta'', u) = ..`: the
    /// reference the structured solve is tested against.
    ///
    /// # Errors
    /// As [`Robot::inverse`].
    pub fn inverse_dense<T: Scalar>(
        &self,
        w: &[T; NW],
        yd: &OutputDerivatives,
    ) -> Result<([T; 4], T), ModelError> {
        let (psi, dpsi) = psi_of_normal(w, yd);
        let tl = psi[2];
        let m1 = self.mass_matrix(tl);
        let b = self.bias(&psi, &dpsi);
        let z = c::<T>(0.0);
        // Columns of [M1 E, -D]: d psi''/d eta'' = (e1, e2, -e4, e3 + e4 + e5).
        let mut k = [[z; 5]; 5];
        let mut rhs = [z; 5];
        for i in 0..NQ {
            k[i][0] = m1[i][0];
            k[i][1] = m1[i][1];
            k[i][2] = -m1[i][3];
            k[i][3] = m1[i][2] + m1[i][3] + m1[i][4];
            k[i][4] = c::<T>(-Self::D[i]);
            rhs[i] = -b[i] - (m1[i][2] + m1[i][3]) * yd.ddy;
        }
        let x = solve_dense(k, rhs).ok_or(ModelError::Singular {
            what: "inverse",
            theta_l: tl.re(),
        })?;
        Ok(([x[0], x[1], x[2], x[3]], x[4]))
    }

    /// Reference dynamics (16): `w' = (eta', p(y_d, y_d', y_d'', eta, eta'))`, and the input `u`.
    ///
    /// # Errors
    /// As [`Robot::inverse`].
    // Always inlined: a sweep calls it at every evaluation, and left to the heuristics some
    // binaries (the criterion benches) kept it out of line and ran 10% slower.
    #[inline(always)]
    pub fn reference_rhs(
        &self,
        w: &SVector<f64, NW>,
        yd: &OutputDerivatives,
    ) -> Result<(SVector<f64, NW>, f64), ModelError> {
        let wa: [f64; NW] = (*w).into();
        let (a, u) = self.inverse(&wa, yd)?;
        Ok((
            SVector::<f64, NW>::from([w[4], w[5], w[6], w[7], a[0], a[1], a[2], a[3]]),
            u,
        ))
    }

    /// Exact Jacobian `d w'/d w` of the reference dynamics at `(w, y_d)`, by forward-mode
    /// automatic differentiation (one dual-number pass per column).
    ///
    /// # Errors
    /// As [`Robot::inverse`].
    pub fn reference_jacobian(
        &self,
        w: &SVector<f64, NW>,
        yd: &OutputDerivatives,
    ) -> Result<SMatrix<f64, NW, NW>, ModelError> {
        let mut jac = SMatrix::<f64, NW, NW>::zeros();
        for j in 0..NW {
            let mut wd = [Dual64::from(0.0); NW];
            for (i, slot) in wd.iter_mut().enumerate() {
                *slot = Dual64::new(w[i], if i == j { 1.0 } else { 0.0 });
            }
            let (a, _) = self.inverse(&wd, yd)?;
            let col = [wd[4], wd[5], wd[6], wd[7], a[0], a[1], a[2], a[3]];
            for i in 0..NW {
                jac[(i, j)] = col[i].eps;
            }
        }
        Ok(jac)
    }

    /// The internal equilibrium at a constant output `y = c`: `w = 0` (`x_p = y_p = 0`,
    /// `theta_l = theta_r = c`, `theta_p = 0`), with `u = 0`.
    pub fn equilibrium(&self, _c: f64) -> SVector<f64, NW> {
        SVector::<f64, NW>::zeros()
    }

    /// Jacobian linearisation `A` of the reference dynamics at the equilibrium of the constant
    /// output `y = c`: the matrix `A_eta` of (23) for `c = 0`, i.e. the linearised zero dynamics
    /// (18) whose eigenvalues are Table 2.
    ///
    /// # Errors
    /// As [`Robot::inverse`].
    pub fn linearisation(&self, c: f64) -> Result<SMatrix<f64, NW, NW>, ModelError> {
        self.reference_jacobian(&self.equilibrium(c), &OutputDerivatives::constant(c))
    }

    /// The relative degree (9)-(10), computed from the model: the order `r` of the first output
    /// derivative that depends on `u`, with `d(y^(r))/du`.
    ///
    /// The output `y = h . psi` is linear in the coordinates (`h = M_phi1` of (13)), so
    /// `y' = L_f h = h . psi'` and `y'' = h . psi''(x, u)`; along `x' = f(x, u)` the input enters
    /// `y^(k)` through `d(L_f^(k-1) h)/dx . df/du`. Both are evaluated at a set of sample states
    /// with `df/du` from a dual-number pass through the forward dynamics (7): order 1 if
    /// `(h, 0) . df/du != 0`, else order 2 if `(0, h) . df/du != 0`.
    ///
    /// # Errors
    /// [`ModelError::NoRelativeDegree`] if neither depends on `u`.
    pub fn relative_degree(&self) -> Result<RelativeDegree, ModelError> {
        let h = [0.0, 0.0, 1.0, 0.0, -1.0];
        // Gradients of L_f^0 h = h . psi and L_f^1 h = h . psi' with respect to x = (psi, psi').
        let gradients: [[f64; NX]; 2] = [
            std::array::from_fn(|i| if i < NQ { h[i] } else { 0.0 }),
            std::array::from_fn(|i| if i >= NQ { h[i - NQ] } else { 0.0 }),
        ];
        for (k, grad) in gradients.iter().enumerate() {
            let mut values = Vec::new();
            for sample in 0..7 {
                let s = sample as f64;
                let psi: [f64; NQ] = std::array::from_fn(|i| 0.3 * (1.3 * s + i as f64).sin());
                let dpsi: [f64; NQ] =
                    std::array::from_fn(|i| 0.7 * (0.9 * s - 2.0 * i as f64).cos());
                // df/du: the velocity rows do not depend on u; the acceleration rows by AD.
                let pd = psi.map(Dual64::from);
                let dpd = dpsi.map(Dual64::from);
                let a = self.accelerations(&pd, &dpd, Dual64::new(0.0, 1.0))?;
                let df_du: [f64; NX] =
                    std::array::from_fn(|i| if i < NQ { 0.0 } else { a[i - NQ].eps });
                values.push((0..NX).map(|i| grad[i] * df_du[i]).sum::<f64>());
            }
            let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if !scale.is_finite() {
                return Err(ModelError::NonFinite {
                    what: "d(y^(k))/du",
                    index: k + 1,
                    value: scale,
                });
            }
            if scale > 0.0 {
                let first = values[0];
                let spread = values
                    .iter()
                    .fold(0.0f64, |m, v| m.max((v - first).abs() / scale));
                return Ok(RelativeDegree {
                    order: k + 1,
                    decoupling: first,
                    spread,
                });
            }
        }
        Err(ModelError::NoRelativeDegree { checked: 2 })
    }
}

/// Solve `B q = r` for the symmetric positive definite upper-left 3x3 block `B` of `m`, by
/// Gaussian elimination without pivoting (stable for SPD matrices). `None` if a pivot is not
/// positive.
#[inline]
fn solve_spd3<T: Scalar>(m: &[[T; NQ]; NQ], r: [T; 3]) -> Option<[T; 3]> {
    let (a00, a01, a02) = (m[0][0], m[0][1], m[0][2]);
    let (a11, a12, a22) = (m[1][1], m[1][2], m[2][2]);
    if a00.re().is_nan() || a00.re() <= 0.0 {
        return None;
    }
    let l10 = m[1][0] / a00;
    let l20 = m[2][0] / a00;
    let b11 = a11 - l10 * a01;
    let b12 = a12 - l10 * a02;
    let b21 = m[2][1] - l20 * a01;
    let b22 = a22 - l20 * a02;
    if b11.re().is_nan() || b11.re() <= 0.0 {
        return None;
    }
    let l21 = b21 / b11;
    let c22 = b22 - l21 * b12;
    if c22.re().is_nan() || c22.re() <= 0.0 {
        return None;
    }
    let r1 = r[1] - l10 * r[0];
    let r2 = r[2] - l20 * r[0] - l21 * r1;
    let q2 = r2 / c22;
    let q1 = (r1 - b12 * q2) / b11;
    let q0 = (r[0] - a01 * q1 - a02 * q2) / a00;
    Some([q0, q1, q2])
}

/// `(psi, psi')` of `w = (eta, eta')` and the output derivatives, equation (21), generic.
#[inline]
fn psi_of_normal<T: Scalar>(w: &[T; NW], yd: &OutputDerivatives) -> ([T; NQ], [T; NQ]) {
    let [xp, yp, tlr, tp, dxp, dyp, dtlr, dtp] = *w;
    let tl = tp + yd.y;
    let dtl = dtp + yd.dy;
    ([xp, yp, tl, tl - tlr, tp], [dxp, dyp, dtl, dtl - dtlr, dtp])
}
