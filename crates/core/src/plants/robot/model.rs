//! The robot's model as a mechanical plant: the inertia matrix, the forces and the torque
//! distribution of (5), the paper's internal coordinates (11)-(14), and the structured solves of
//! the forward dynamics (7) and of the inverse map (15)-(16)/(22); energy and relative degree.
//!
//! Everything is written once, generic over [`Scalar`], so that the same code gives values on
//! `f64` and exact derivatives on dual numbers.

use nalgebra::{Const, OMatrix, OVector, SVector, U4, U5};
use num_dual::Dual64;

use super::{ModelError, Parameters, Variant, NQ, NX};
use crate::linalg::Scalar;
use crate::plants::Mechanical;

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

/// The paper's output row (6): `y = theta_l - theta_p`.
pub const OUTPUT_ROW: [f64; NQ] = [0.0, 0.0, 1.0, 0.0, -1.0];

/// The paper's internal coordinates (11)-(14): `eta = (x_p, y_p, theta_l - theta_r, theta_p)`.
pub const COMPLEMENT_ROWS: [[f64; NQ]; 4] = [
    [1.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, -1.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 1.0],
];

#[inline(always)]
fn to_array<T: Scalar>(v: &OVector<T, U5>) -> [T; NQ] {
    [v[0], v[1], v[2], v[3], v[4]]
}

/// The robot is a mechanical plant: (5) is `M1(psi) psi'' + f(psi, psi') = D u` with
/// `f = H + M2 psi' + M3 psi`, output `y = theta_l - theta_p`. Its normal form is
/// [`MechanicalPlant<Robot>`](crate::plants::MechanicalPlant) ([`RobotPlant`](super::RobotPlant)),
/// in the paper's coordinates (11)-(14), with the structured solves of (7) and of the inverse
/// map as fast paths (the generic solve is their test).
impl Mechanical for Robot {
    type Dof = U5;
    type Error = ModelError;

    fn kind(&self) -> &'static str {
        "robot"
    }

    fn dof(&self) -> U5 {
        Const
    }

    fn mass<T: Scalar>(&self, q: &OVector<T, U5>) -> Result<OMatrix<T, U5, U5>, ModelError> {
        let m = self.mass_matrix(q[2]);
        Ok(OMatrix::<T, U5, U5>::from_fn(|i, j| m[i][j]))
    }

    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, U5>,
        dq: &OVector<T, U5>,
    ) -> Result<OVector<T, U5>, ModelError> {
        let b = self.bias(&to_array(q), &to_array(dq));
        Ok(OVector::<T, U5>::from_fn(|i, _| b[i]))
    }

    fn input<T: Scalar>(&self, _q: &OVector<T, U5>) -> Result<OVector<T, U5>, ModelError> {
        Ok(OVector::<T, U5>::from_fn(|i, _| T::from(Self::D[i])))
    }

    fn output(&self) -> OVector<f64, U5> {
        OVector::<f64, U5>::from_fn(|i, _| OUTPUT_ROW[i])
    }

    fn coordinate_names(&self) -> Vec<String> {
        ["x_p", "y_p", "theta_l", "theta_r", "theta_p"]
            .map(String::from)
            .to_vec()
    }

    fn complement(&self) -> Option<OMatrix<f64, U4, U5>> {
        Some(OMatrix::<f64, U4, U5>::from_fn(|i, j| {
            COMPLEMENT_ROWS[i][j]
        }))
    }

    fn internal_coordinate_names(&self) -> Option<Vec<String>> {
        Some(
            ["x_p", "y_p", "theta_lr", "theta_p"]
                .map(String::from)
                .to_vec(),
        )
    }

    /// (21): `theta_l = theta_p + y`, `theta_r = theta_l - (theta_l - theta_r)`.
    #[inline(always)]
    fn configuration<T: Scalar>(&self, y: T, eta: &OVector<T, U4>) -> Option<OVector<T, U5>> {
        let tl = eta[3] + y;
        Some(OVector::<T, U5>::new(
            eta[0],
            eta[1],
            tl,
            tl - eta[2],
            eta[3],
        ))
    }

    /// The structured solve of (7) ([`Robot::accelerations`]).
    #[inline(always)]
    fn accelerations<T: Scalar>(
        &self,
        q: &OVector<T, U5>,
        dq: &OVector<T, U5>,
        u: T,
    ) -> Option<Result<OVector<T, U5>, ModelError>> {
        Some(
            Robot::accelerations(self, &to_array(q), &to_array(dq), u)
                .map(|a| OVector::<T, U5>::from_fn(|i, _| a[i])),
        )
    }

    /// The inverse map: (4) with the constraint `theta_l'' - theta_p'' = y_d''` solved for the
    /// internal accelerations `eta''` and the input `u`, `p(.)` of (16) and `u` of (15)/(22).
    /// `M1 = blockdiag(B, I_r, I_p)` and `D = (0, 0, 0, D3, D4)`: the first three rows of (5)
    /// give `(x_p'', y_p'', theta_l'')` with `theta_l'' = eta4'' + y_d''` (`eta4 = theta_p`);
    /// the platform row then gives `u`, the rotor row `theta_r'' = theta_l'' - eta3''`.
    #[inline(always)]
    fn constrained<T: Scalar>(
        &self,
        q: &OVector<T, U5>,
        dq: &OVector<T, U5>,
        ddy: f64,
    ) -> Option<Result<(OVector<T, U4>, T), ModelError>> {
        let (psi, dpsi) = (to_array(q), to_array(dq));
        let tl = psi[2];
        let sc = tl.sin_cos();
        let m1 = self.mass_matrix_sc(sc);
        let b = self.bias_sc(&psi, &dpsi, sc);
        let Some(q) = solve_spd3(&m1, [-b[0], -b[1], -b[2]]) else {
            return Some(Err(ModelError::Singular {
                what: "inverse",
                theta_l: tl.re(),
            }));
        };
        let tp_dd = q[2] - ddy;
        let u = (m1[4][4] * tp_dd + b[4]) / Self::D[4];
        let tr_dd = (u * Self::D[3] - b[3]) / m1[3][3];
        Some(Ok((
            OVector::<T, U4>::new(q[0], q[1], q[2] - tr_dd, tp_dd),
            u,
        )))
    }
}
