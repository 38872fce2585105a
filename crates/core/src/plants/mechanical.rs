//! Mechanical plants `M(q) q'' + f(q, q') = B(q) u`, output `y = c . q`, and their normal form.
//!
//! A Rust user describes the plant by implementing [`Mechanical`]: the mass matrix `M(q)`, the
//! forces `f(q, q')` (everything but the inertia term: Coriolis, springs, friction, gravity)
//! and the input direction `B(q)`, generic over the scalar, and the constant output row `c`.
//! [`MechanicalPlant`] derives the rest:
//!
//! * coordinates: a complement `N` with `[c; N]` invertible (the model's own, or the unit rows
//!   of every coordinate but the one `c` weights most), so that `q = E y + P eta`, `eta = N q`,
//!   and the internal state `w = (eta, eta')`;
//! * the reference dynamics and the input by one linear solve: with `q = E y_d + P eta`,
//!   `q' = E y_d' + P eta'`, the plant's `n` equations `[M P, -B] (eta'', u) = -f - M E y_d''`
//!   are linear in the `n` unknowns `(eta'', u)`;
//! * the equilibria `w*(c)`: Newton's method on `f(q(c, eta), 0) = B u` (exact Jacobian by
//!   dual numbers), from `eta = 0`;
//! * the relative degree 2, checked: `c M^{-1} B` must not vanish at the equilibrium
//!   ([`MechanicalError::NoRelativeDegree`]);
//! * the plant's own right-hand side `x' = (q', M^{-1} (B u - f))`.
//!
//! The choice of `N` changes the coordinates, not `u_d`, `q_d` nor the zero-dynamics
//! eigenvalues.
//!
//! # Example: the cart-pole
//!
//! ```
//! use stinv::plants::{Mechanical, MechanicalPlant};
//! use stinv::integrate::{Const, OMatrix, OVector, U2};
//! use stinv::system::{NormalForm, Scalar};
//!
//! /// Cart (mass 1) and pole (point mass 0.1 on a massless rod of 0.5 m), angle from upright.
//! struct CartPole;
//!
//! impl Mechanical for CartPole {
//!     type Dof = U2;
//!     type Error = std::convert::Infallible;
//!     fn dof(&self) -> U2 { Const }
//!     fn mass<T: Scalar>(&self, q: &OVector<T, U2>) -> Result<OMatrix<T, U2, U2>, Self::Error> {
//!         let (mc, mp, l) = (1.0, 0.1, 0.5);
//!         let off = q[1].cos() * (mp * l);
//!         Ok(OMatrix::<T, U2, U2>::new(T::from(mc + mp), off, off, T::from(mp * l * l)))
//!     }
//!     fn forces<T: Scalar>(&self, q: &OVector<T, U2>, dq: &OVector<T, U2>) -> Result<OVector<T, U2>, Self::Error> {
//!         let (mp, l, g) = (0.1, 0.5, 9.81);
//!         let s = q[1].sin();
//!         Ok(OVector::<T, U2>::new(-(s * dq[1] * dq[1]) * (mp * l), -s * (mp * g * l)))
//!     }
//!     fn input<T: Scalar>(&self, _q: &OVector<T, U2>) -> Result<OVector<T, U2>, Self::Error> {
//!         Ok(OVector::<T, U2>::new(T::from(1.0), T::from(0.0)))
//!     }
//!     fn output(&self) -> OVector<f64, U2> { OVector::<f64, U2>::new(1.0, 0.0) }
//! }
//!
//! let plant = MechanicalPlant::new(CartPole)?;
//! // Zero dynamics theta'' = (g / l) sin theta: a saddle at +-sqrt(g / l).
//! let a = plant.linearisation(0.0)?;
//! assert!((a[(1, 0)] - 9.81 / 0.5).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// nalgebra's dimension types make the signatures of a dimension-generic model long; aliases
// (`DofM1`, `MechState`, `MechInternal`) name the ones that recur.
#![allow(clippy::type_complexity)]

use std::fmt::Debug;

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimDiff, DimMul, DimProd, DimSub, OMatrix, OVector, U1, U2};
use num_dual::Dual64;

use crate::linalg::{solve_in_place, Newton, NewtonError};
use crate::system::{Jet, NormalForm, Plant, Scalar};

/// The number of coordinates of `M` minus one: the dimension of `eta`.
pub type DofM1<M> = DimDiff<<M as Mechanical>::Dof, U1>;
/// The state dimension `2n` of a mechanical plant.
pub type MechState<M> = DimProd<<M as Mechanical>::Dof, U2>;
/// The internal dimension `2n - 2` of a mechanical plant.
pub type MechInternal<M> = DimDiff<MechState<M>, U2>;

/// A mechanical plant `M(q) q'' + f(q, q') = B(q) u` with output `y = c . q`: implement
/// [`mass`](Mechanical::mass), [`forces`](Mechanical::forces), [`input`](Mechanical::input) and
/// [`output`](Mechanical::output), then wrap it in [`MechanicalPlant`]. The optional methods
/// are fast paths and names.
pub trait Mechanical {
    /// The number of coordinates `n` (`Const<n>`, or `Dyn` for a plant known at run time).
    type Dof: Dim + DimSub<U1> + DimMul<U2, Output: DimSub<U2>>;
    /// The model's own error type (use [`std::convert::Infallible`] when nothing can fail); its
    /// [`Diagnose`](crate::diagnostic::Diagnose) says what a failure means to a front end
    /// (`impl Diagnose for MyError {}`: numerical).
    type Error: std::error::Error + crate::diagnostic::Diagnose + Clone + Send + Sync + 'static;

    /// The value of `n`.
    fn dof(&self) -> Self::Dof;

    /// The plant's kind ([`Plant::kind`]); `"mechanical"` unless
    /// the implementation says otherwise.
    fn kind(&self) -> &'static str {
        "mechanical"
    }

    /// The mass matrix `M(q)` (symmetric positive definite for a physical plant).
    ///
    /// # Errors
    /// Whatever the model cannot evaluate.
    fn mass<T: Scalar>(
        &self,
        q: &OVector<T, Self::Dof>,
    ) -> Result<OMatrix<T, Self::Dof, Self::Dof>, Self::Error>
    where
        DefaultAllocator: Allocator<Self::Dof> + Allocator<Self::Dof, Self::Dof>;

    /// Every term but the inertia: `f(q, q')` (Coriolis and centrifugal terms, springs,
    /// friction, gravity), with the sign convention `M q'' + f = B u`.
    ///
    /// # Errors
    /// Whatever the model cannot evaluate.
    fn forces<T: Scalar>(
        &self,
        q: &OVector<T, Self::Dof>,
        dq: &OVector<T, Self::Dof>,
    ) -> Result<OVector<T, Self::Dof>, Self::Error>
    where
        DefaultAllocator: Allocator<Self::Dof>;

    /// The input direction `B(q)`.
    ///
    /// # Errors
    /// Whatever the model cannot evaluate.
    fn input<T: Scalar>(
        &self,
        q: &OVector<T, Self::Dof>,
    ) -> Result<OVector<T, Self::Dof>, Self::Error>
    where
        DefaultAllocator: Allocator<Self::Dof>;

    /// The output row `c` of `y = c . q` (constant).
    fn output(&self) -> OVector<f64, Self::Dof>
    where
        DefaultAllocator: Allocator<Self::Dof>;

    /// The names of the coordinates (`q0, q1, ..` by default); the states are these and their
    /// rates, `d` prefixed.
    fn coordinate_names(&self) -> Vec<String> {
        (0..self.dof().value()).map(|i| format!("q{i}")).collect()
    }

    /// The names of the rates (`d` and the coordinate's name by default).
    fn rate_names(&self) -> Vec<String> {
        self.coordinate_names()
            .iter()
            .map(|s| format!("d{s}"))
            .collect()
    }

    /// The rows `N` (`(n-1) x n`) of the internal coordinates `eta = N q`, if the model has its
    /// own (the paper's for the robot); `None` lets [`MechanicalPlant`] choose.
    fn complement(&self) -> Option<OMatrix<f64, DimDiff<Self::Dof, U1>, Self::Dof>>
    where
        DefaultAllocator: Allocator<DimDiff<Self::Dof, U1>, Self::Dof>,
    {
        None
    }

    /// The names of the internal coordinates `eta` (with [`complement`](Mechanical::complement)).
    fn internal_coordinate_names(&self) -> Option<Vec<String>> {
        None
    }

    /// Fast path of `q = E y + P eta` for the model's own [`complement`](Mechanical::complement)
    /// (`None`: the generic product). Used for positions and, with the rates, velocities.
    fn configuration<T: Scalar>(
        &self,
        _y: T,
        _eta: &OVector<T, DimDiff<Self::Dof, U1>>,
    ) -> Option<OVector<T, Self::Dof>>
    where
        DefaultAllocator: Allocator<Self::Dof> + Allocator<DimDiff<Self::Dof, U1>>,
    {
        None
    }

    /// Fast path of the forward dynamics `q'' = M^{-1} (B u - f)` (`None`: the generic solve).
    fn accelerations<T: Scalar>(
        &self,
        _q: &OVector<T, Self::Dof>,
        _dq: &OVector<T, Self::Dof>,
        _u: T,
    ) -> Option<Result<OVector<T, Self::Dof>, Self::Error>>
    where
        DefaultAllocator: Allocator<Self::Dof>,
    {
        None
    }

    /// Fast path of the structured solve `[M P, -B] (eta'', u) = -f - M E y''` for the model's
    /// own [`complement`](Mechanical::complement) (`None`: the generic solve). An override must
    /// solve exactly these equations (the generic solve is the test of it).
    #[allow(clippy::type_complexity)]
    fn constrained<T: Scalar>(
        &self,
        _q: &OVector<T, Self::Dof>,
        _dq: &OVector<T, Self::Dof>,
        _ddy: f64,
    ) -> Option<Result<(OVector<T, DimDiff<Self::Dof, U1>>, T), Self::Error>>
    where
        DefaultAllocator: Allocator<Self::Dof> + Allocator<DimDiff<Self::Dof, U1>>,
    {
        None
    }
}

/// Errors of a mechanical plant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MechanicalError<E: std::error::Error> {
    /// The model's own error.
    #[error(transparent)]
    Model(E),
    /// The output row `c` is zero or not finite.
    #[error("invalid output row c = {c:?}: {reason}")]
    InvalidOutput {
        /// The row.
        c: Vec<f64>,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The given complement `N` does not complete `c` to an invertible matrix.
    #[error("the internal coordinates N do not complete the output row c to an invertible [c; N] (condition number {condition:e})")]
    InvalidComplement {
        /// The condition number of `[c; N]`.
        condition: f64,
    },
    /// A linear solve with the mass matrix failed.
    #[error("singular {what} at q = {q:?}")]
    Singular {
        /// Which solve (`"mass matrix"` or `"constrained system [M P, -B]"`).
        what: &'static str,
        /// The coordinates (real parts).
        q: Vec<f64>,
    },
    /// `c M^{-1} B` vanishes: the output does not have relative degree 2.
    #[error("the output has no relative degree 2 at the equilibrium of y = {y}: c M^-1 B = {value:e} (the input does not reach y'')")]
    NoRelativeDegree {
        /// The output value of the equilibrium.
        y: f64,
        /// `c M^{-1} B`.
        value: f64,
    },
    /// Newton's method found no equilibrium at the constant output.
    #[error("no equilibrium found at y = {y}: residual {residual:e} after {iterations} Newton iterations")]
    NoEquilibrium {
        /// The output value.
        y: f64,
        /// The last residual `|f(q, 0) - B u|`.
        residual: f64,
        /// Iterations done.
        iterations: usize,
    },
    /// A non-finite value from the model.
    #[error("non-finite {what} {value} (component {index}) at q = {q:?}")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// Its component.
        index: usize,
        /// The value.
        value: f64,
        /// The coordinates.
        q: Vec<f64>,
    },
}

fn reals<T: Scalar, D: Dim>(v: &OVector<T, D>) -> Vec<f64>
where
    DefaultAllocator: Allocator<D>,
{
    v.iter().map(|x| x.re()).collect()
}

/// A [`Mechanical`] model with its normal form: a [`Plant`] and a [`NormalForm`] of relative
/// degree 2 (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct MechanicalPlant<M: Mechanical>
where
    DefaultAllocator: Allocator<M::Dof> + Allocator<DofM1<M>, M::Dof> + Allocator<M::Dof, DofM1<M>>,
{
    model: M,
    c: OVector<f64, M::Dof>,
    n: OMatrix<f64, DofM1<M>, M::Dof>,
    e: OVector<f64, M::Dof>,
    p: OMatrix<f64, M::Dof, DofM1<M>>,
    /// The nonzero entries `(row, value)` of each column of `P` (usually one or two: the
    /// products `M P` of the generic solve skip the zeros without scanning them).
    p_cols: Vec<Vec<(usize, f64)>>,
    /// The nonzero entries of `E`.
    e_nz: Vec<(usize, f64)>,
}

impl<M: Mechanical> PartialEq for MechanicalPlant<M>
where
    M: PartialEq,
    DefaultAllocator: Allocator<M::Dof> + Allocator<DofM1<M>, M::Dof> + Allocator<M::Dof, DofM1<M>>,
{
    fn eq(&self, other: &Self) -> bool {
        self.model == other.model && self.n == other.n
    }
}

impl<M: Mechanical> MechanicalPlant<M>
where
    DefaultAllocator: Allocator<M::Dof>
        + Allocator<M::Dof, M::Dof>
        + Allocator<DofM1<M>>
        + Allocator<DofM1<M>, M::Dof>
        + Allocator<M::Dof, DofM1<M>>
        + Allocator<MechState<M>>
        + Allocator<MechInternal<M>>,
{
    /// Wrap `model`: choose the internal coordinates, and check that the output has relative
    /// degree 2 at the equilibrium of `y = 0`.
    ///
    /// # Errors
    /// [`MechanicalError::InvalidOutput`], [`MechanicalError::InvalidComplement`], and as
    /// [`MechanicalPlant::check_relative_degree`].
    pub fn new(model: M) -> Result<Self, MechanicalError<M::Error>> {
        let plant = Self::unchecked(model)?;
        plant.check_relative_degree(0.0)?;
        Ok(plant)
    }

    /// Wrap `model` without the relative-degree check (the coordinates are still chosen and
    /// checked).
    ///
    /// # Errors
    /// [`MechanicalError::InvalidOutput`], [`MechanicalError::InvalidComplement`].
    pub fn unchecked(model: M) -> Result<Self, MechanicalError<M::Error>> {
        let dof = model.dof();
        let n = dof.value();
        let c = model.output();
        let bad = |reason| MechanicalError::InvalidOutput {
            c: c.iter().copied().collect(),
            reason,
        };
        if c.len() != n {
            return Err(bad("its length is not the number of coordinates"));
        }
        if c.iter().any(|v| !v.is_finite()) {
            return Err(bad("it is not finite"));
        }
        let (pivot, &cmax) = c
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
            .ok_or_else(|| bad("there are no coordinates"))?;
        if cmax == 0.0 {
            return Err(bad("it is zero"));
        }
        let dm1 = dof.sub(U1);
        let own = model.complement();
        let chosen = own.is_none();
        // The unit rows of every coordinate but the one c weights most.
        let rows = own.unwrap_or_else(|| {
            OMatrix::<f64, DofM1<M>, M::Dof>::from_fn_generic(dm1, dof, |i, j| {
                let k = if i < pivot { i } else { i + 1 };
                if j == k {
                    1.0
                } else {
                    0.0
                }
            })
        });
        let plant = Self::with_rows(model, c, rows)?;
        if !chosen {
            return Ok(plant);
        }
        // Better coordinates follow the rest configurations: with E = dq*/dy at y = 0, the rows
        // e_i - (E_i / E_j) e_j (j where |E_j| is largest) annihilate E, so that the internal
        // coordinates stay put while the output moves between rest values (for the robot the
        // paper's theta_r - theta_l). Where the tangent is not available, the unit rows stay.
        let Ok(e) = plant.equilibrium_tangent(0.0) else {
            return Ok(plant);
        };
        let emax = e.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if !emax.is_finite() || emax == 0.0 {
            return Ok(plant);
        }
        let clean = |v: f64| if v.abs() <= 1e-12 * emax { 0.0 } else { v };
        let j = (0..n).find(|&j| e[j].abs() == emax).unwrap_or(pivot);
        let rows = OMatrix::<f64, DofM1<M>, M::Dof>::from_fn_generic(dm1, dof, |i, col| {
            let k = if i < j { i } else { i + 1 };
            let unit = if col == k { 1.0 } else { 0.0 };
            if col == j {
                // (+ 0.0 turns -0.0 into 0.0: the rows print as they read)
                -clean(e[k]) / e[j] + 0.0
            } else {
                unit
            }
        });
        let MechanicalPlant { model, c, .. } = plant;
        Self::with_rows(model, c, rows)
    }

    /// The plant in the internal coordinates `eta = rows q`, checked.
    fn with_rows(
        model: M,
        c: OVector<f64, M::Dof>,
        rows: OMatrix<f64, DofM1<M>, M::Dof>,
    ) -> Result<Self, MechanicalError<M::Error>> {
        let dof = c.shape_generic().0;
        let n = dof.value();
        let dm1 = dof.sub(U1);
        // [c; N]^{-1} = [E P].
        let full =
            nalgebra::DMatrix::from_fn(n, n, |i, j| if i == 0 { c[j] } else { rows[(i - 1, j)] });
        let condition = crate::linalg::split::condition_number::<nalgebra::Dyn>(&full);
        let inv = match full.clone().try_inverse() {
            Some(inv) if condition.is_finite() && condition < 1e12 => inv,
            _ => return Err(MechanicalError::InvalidComplement { condition }),
        };
        let e = OVector::<f64, M::Dof>::from_fn_generic(dof, U1, |i, _| inv[(i, 0)]);
        let p = OMatrix::<f64, M::Dof, DofM1<M>>::from_fn_generic(dof, dm1, |i, j| inv[(i, j + 1)]);
        let p_cols = (0..n - 1)
            .map(|j| {
                (0..n)
                    .filter(|&l| p[(l, j)] != 0.0)
                    .map(|l| (l, p[(l, j)]))
                    .collect()
            })
            .collect();
        let e_nz = (0..n).filter(|&l| e[l] != 0.0).map(|l| (l, e[l])).collect();
        Ok(Self {
            model,
            c,
            n: rows,
            e,
            p,
            p_cols,
            e_nz,
        })
    }

    /// The model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The output row `c`.
    pub fn c(&self) -> &OVector<f64, M::Dof> {
        &self.c
    }

    /// The internal coordinates' rows `N` (`eta = N q`).
    pub fn complement_rows(&self) -> &OMatrix<f64, DofM1<M>, M::Dof> {
        &self.n
    }

    /// `(E, P)` of `q = E y + P eta`.
    pub fn embedding(&self) -> (&OVector<f64, M::Dof>, &OMatrix<f64, M::Dof, DofM1<M>>) {
        (&self.e, &self.p)
    }

    /// `q = E y + P eta` (the model's fast path if it has one).
    #[inline(always)]
    pub fn configuration<T: Scalar>(&self, y: T, eta: &OVector<T, DofM1<M>>) -> OVector<T, M::Dof> {
        if let Some(q) = self.model.configuration(y, eta) {
            return q;
        }
        let dof = self.c.shape_generic().0;
        OVector::<T, M::Dof>::from_fn_generic(dof, U1, |i, _| {
            let mut s = y * self.e[i];
            for j in 0..eta.len() {
                let pij = self.p[(i, j)];
                if pij != 0.0 {
                    s += eta[j] * pij;
                }
            }
            s
        })
    }

    /// `eta = N q`.
    pub fn internal_coordinates(&self, q: &OVector<f64, M::Dof>) -> OVector<f64, DofM1<M>> {
        &self.n * q
    }

    /// The forward dynamics `q'' = M^{-1} (B u - f)`.
    ///
    /// # Errors
    /// The model's errors; [`MechanicalError::Singular`] for a singular mass matrix.
    pub fn accelerations<T: Scalar>(
        &self,
        q: &OVector<T, M::Dof>,
        dq: &OVector<T, M::Dof>,
        u: T,
    ) -> Result<OVector<T, M::Dof>, MechanicalError<M::Error>> {
        if let Some(a) = self.model.accelerations(q, dq, u) {
            return a.map_err(MechanicalError::Model);
        }
        let mut m = self.model.mass(q).map_err(MechanicalError::Model)?;
        let f = self.model.forces(q, dq).map_err(MechanicalError::Model)?;
        let b = self.model.input(q).map_err(MechanicalError::Model)?;
        let mut rhs = b * u - f;
        if !solve_in_place(&mut m, &mut rhs) {
            return Err(MechanicalError::Singular {
                what: "mass matrix",
                q: reals(q),
            });
        }
        Ok(rhs)
    }

    /// `(eta'', u)` from the structured solve `[M P, -B] (eta'', u) = -f - M E y''` (the
    /// model's fast path if it has one).
    ///
    /// # Errors
    /// The model's errors; [`MechanicalError::Singular`] where `[M P, -B]` is singular (where
    /// `c M^{-1} B` vanishes).
    #[allow(clippy::type_complexity)]
    #[inline(always)]
    pub fn constrained<T: Scalar>(
        &self,
        q: &OVector<T, M::Dof>,
        dq: &OVector<T, M::Dof>,
        ddy: f64,
    ) -> Result<(OVector<T, DofM1<M>>, T), MechanicalError<M::Error>> {
        if let Some(r) = self.model.constrained(q, dq, ddy) {
            return r.map_err(MechanicalError::Model);
        }
        let dof = self.c.shape_generic().0;
        let n = dof.value();
        let m = self.model.mass(q).map_err(MechanicalError::Model)?;
        let f = self.model.forces(q, dq).map_err(MechanicalError::Model)?;
        let b = self.model.input(q).map_err(MechanicalError::Model)?;
        // Columns of K: M P (the n - 1 internal accelerations), then -B (the input).
        let mut k = OMatrix::<T, M::Dof, M::Dof>::from_fn_generic(dof, dof, |i, j| {
            if j + 1 < n {
                let mut s = T::from(0.0);
                for &(l, plj) in &self.p_cols[j] {
                    s += m[(i, l)] * plj;
                }
                s
            } else {
                -b[i]
            }
        });
        let mut rhs = OVector::<T, M::Dof>::from_fn_generic(dof, U1, |i, _| {
            let mut me = T::from(0.0);
            for &(l, el) in &self.e_nz {
                me += m[(i, l)] * el;
            }
            -f[i] - me * ddy
        });
        if !solve_in_place(&mut k, &mut rhs) {
            return Err(MechanicalError::Singular {
                what: "constrained system [M P, -B]",
                q: reals(q),
            });
        }
        let dm1 = dof.sub(U1);
        let eta_dd = OVector::<T, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| rhs[i]);
        Ok((eta_dd, rhs[n - 1]))
    }

    /// `c M^{-1} B` at `q`: how the input reaches `y''` (never zero for relative degree 2).
    ///
    /// # Errors
    /// As [`MechanicalPlant::accelerations`].
    pub fn input_gain(&self, q: &OVector<f64, M::Dof>) -> Result<f64, MechanicalError<M::Error>> {
        let zero = OVector::<f64, M::Dof>::zeros_generic(q.shape_generic().0, U1);
        let a1 = self.accelerations(q, &zero, 1.0)?;
        let a0 = self.accelerations(q, &zero, 0.0)?;
        Ok(self.c.dot(&(a1 - a0)))
    }

    /// Error unless `c M^{-1} B` is nonzero (relative to `|c| |M^{-1} B|`) at the equilibrium
    /// of `y`.
    ///
    /// # Errors
    /// [`MechanicalError::NoRelativeDegree`], or as [`MechanicalPlant::equilibrium_coordinates`].
    pub fn check_relative_degree(&self, y: f64) -> Result<f64, MechanicalError<M::Error>> {
        let (eta, _) = self.equilibrium_coordinates(y)?;
        let q = self.configuration(y, &eta);
        let zero = OVector::<f64, M::Dof>::zeros_generic(q.shape_generic().0, U1);
        let a1 = self.accelerations(&q, &zero, 1.0)?;
        let a0 = self.accelerations(&q, &zero, 0.0)?;
        let minv_b = a1 - a0;
        let value = self.c.dot(&minv_b);
        let scale = self.c.norm() * minv_b.norm();
        if !(value.is_finite() && value.abs() > 1e-12 * scale && scale > 0.0) {
            return Err(MechanicalError::NoRelativeDegree { y, value });
        }
        Ok(value)
    }

    /// The residual `f(q(y, eta), 0) - B(q) u` of the rest equations at `z = (eta, u)`.
    fn rest_residual(
        &self,
        z: &[Dual64],
        y: Dual64,
    ) -> Result<Vec<Dual64>, MechanicalError<M::Error>> {
        let dof = self.c.shape_generic().0;
        let n = dof.value();
        let dm1 = dof.sub(U1);
        let eta = OVector::<Dual64, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| z[i]);
        let q = self.configuration(y, &eta);
        let zero = OVector::<Dual64, M::Dof>::zeros_generic(dof, U1);
        let f = self
            .model
            .forces(&q, &zero)
            .map_err(MechanicalError::Model)?;
        let b = self.model.input(&q).map_err(MechanicalError::Model)?;
        Ok((0..n).map(|i| f[i] - b[i] * z[n - 1]).collect())
    }

    /// The tangent `dq*/dy` of the rest configurations at the output `y` (implicit function
    /// theorem on the rest equations; `c . dq*/dy = 1`).
    ///
    /// # Errors
    /// As [`MechanicalPlant::equilibrium_coordinates`]; [`MechanicalError::Singular`] when the
    /// rest equations' Jacobian is singular.
    pub fn equilibrium_tangent(
        &self,
        y: f64,
    ) -> Result<OVector<f64, M::Dof>, MechanicalError<M::Error>> {
        let (eta, u) = self.equilibrium_coordinates(y)?;
        let n = self.c.len();
        let mut z: Vec<f64> = eta.iter().copied().collect();
        z.push(u);
        let real: Vec<Dual64> = z.iter().map(|&v| Dual64::from(v)).collect();
        let mut jac = nalgebra::DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            let mut zd = real.clone();
            zd[j] = zd[j].derivative();
            for (i, r) in self.rest_residual(&zd, Dual64::from(y))?.iter().enumerate() {
                jac[(i, j)] = r.eps;
            }
        }
        let dr_dy = self.rest_residual(&real, Dual64::from(y).derivative())?;
        let mut dz = nalgebra::DVector::from_iterator(n, dr_dy.iter().map(|r| -r.eps));
        if !solve_in_place(&mut jac, &mut dz) {
            return Err(MechanicalError::Singular {
                what: "rest equations",
                q: reals(&self.configuration(y, &eta)),
            });
        }
        let deta =
            OVector::<f64, DofM1<M>>::from_fn_generic(eta.shape_generic().0, U1, |i, _| dz[i]);
        Ok(self.configuration(1.0, &deta))
    }

    /// The rest configuration at the output `y`: `(eta*, u*)` with `f(q(y, eta*), 0) = B u*`,
    /// by Newton's method from `eta = 0, u = 0` (exact Jacobian by dual numbers).
    ///
    /// # Errors
    /// [`MechanicalError::NoEquilibrium`] when Newton's method does not converge, or the
    /// model's errors.
    pub fn equilibrium_coordinates(
        &self,
        y: f64,
    ) -> Result<(OVector<f64, DofM1<M>>, f64), MechanicalError<M::Error>> {
        let n = self.c.len();
        let dm1 = self.c.shape_generic().0.sub(U1);
        let residual = |z: &[Dual64]| self.rest_residual(z, Dual64::from(y));
        let z = Newton::default()
            .solve(residual, vec![0.0; n])
            .map_err(|error| match error {
                NewtonError::Residual(error) => error,
                NewtonError::NoRoot {
                    residual,
                    iterations,
                } => MechanicalError::NoEquilibrium {
                    y,
                    residual,
                    iterations,
                },
            })?;
        let eta = OVector::<f64, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| z[i]);
        Ok((eta, z[n - 1]))
    }
}

impl<M: Mechanical> Plant for MechanicalPlant<M>
where
    DefaultAllocator: Allocator<M::Dof>
        + Allocator<M::Dof, M::Dof>
        + Allocator<DofM1<M>>
        + Allocator<DofM1<M>, M::Dof>
        + Allocator<M::Dof, DofM1<M>>
        + Allocator<MechState<M>>
        + Allocator<MechInternal<M>>,
    M::Error: Debug,
{
    type State = MechState<M>;
    type Error = MechanicalError<M::Error>;

    fn state_dim(&self) -> Self::State {
        self.model.dof().mul(U2)
    }

    #[inline(always)]
    fn rhs<T: Scalar>(
        &self,
        x: &OVector<T, Self::State>,
        u: T,
    ) -> Result<OVector<T, Self::State>, Self::Error> {
        let dof = self.c.shape_generic().0;
        let n = dof.value();
        let q = OVector::<T, M::Dof>::from_fn_generic(dof, U1, |i, _| x[i]);
        let dq = OVector::<T, M::Dof>::from_fn_generic(dof, U1, |i, _| x[n + i]);
        let a = self.accelerations(&q, &dq, u)?;
        Ok(OVector::<T, Self::State>::from_fn_generic(
            x.shape_generic().0,
            U1,
            |i, _| if i < n { dq[i] } else { a[i - n] },
        ))
    }

    #[inline(always)]
    fn output<T: Scalar>(&self, x: &OVector<T, Self::State>, _u: T) -> T {
        let mut y = T::from(0.0);
        for (i, &ci) in self.c.iter().enumerate() {
            if ci != 0.0 {
                y += x[i] * ci;
            }
        }
        y
    }

    fn kind(&self) -> &'static str {
        self.model.kind()
    }

    fn state_names(&self) -> Vec<String> {
        let q = self.model.coordinate_names();
        q.into_iter().chain(self.model.rate_names()).collect()
    }
}

impl<M: Mechanical> NormalForm for MechanicalPlant<M>
where
    DefaultAllocator: Allocator<M::Dof>
        + Allocator<M::Dof, M::Dof>
        + Allocator<DofM1<M>>
        + Allocator<DofM1<M>, M::Dof>
        + Allocator<M::Dof, DofM1<M>>
        + Allocator<MechState<M>>
        + Allocator<MechInternal<M>>,
    M::Error: Debug,
{
    type Internal = MechInternal<M>;

    fn internal_dim(&self) -> Self::Internal {
        self.model.dof().mul(U2).sub(U2)
    }

    fn relative_degree(&self) -> usize {
        2
    }

    #[inline(always)]
    fn internal<T: Scalar>(
        &self,
        w: &OVector<T, Self::Internal>,
        jet: &Jet,
    ) -> Result<(OVector<T, Self::Internal>, T), Self::Error> {
        let dm1 = self.c.shape_generic().0.sub(U1);
        let m = dm1.value();
        let eta = OVector::<T, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| w[i]);
        let deta = OVector::<T, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| w[m + i]);
        let q = self.configuration(T::from(jet.y()), &eta);
        let dq = self.configuration(T::from(jet.d(1)), &deta);
        let (eta_dd, u) = self.constrained(&q, &dq, jet.d(2))?;
        Ok((
            OVector::<T, Self::Internal>::from_fn_generic(w.shape_generic().0, U1, |i, _| {
                if i < m {
                    deta[i]
                } else {
                    eta_dd[i - m]
                }
            }),
            u,
        ))
    }

    #[inline]
    fn full_state(&self, w: &OVector<f64, Self::Internal>, jet: &Jet) -> OVector<f64, Self::State> {
        let dm1 = self.c.shape_generic().0.sub(U1);
        let m = dm1.value();
        let n = m + 1;
        let eta = OVector::<f64, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| w[i]);
        let deta = OVector::<f64, DofM1<M>>::from_fn_generic(dm1, U1, |i, _| w[m + i]);
        let q = self.configuration(jet.y(), &eta);
        let dq = self.configuration(jet.d(1), &deta);
        OVector::<f64, Self::State>::from_fn_generic(self.state_dim(), U1, |i, _| {
            if i < n {
                q[i]
            } else {
                dq[i - n]
            }
        })
    }

    fn internal_state(&self, x: &OVector<f64, Self::State>) -> OVector<f64, Self::Internal> {
        let dof = self.c.shape_generic().0;
        let n = dof.value();
        let m = n - 1;
        let q = OVector::<f64, M::Dof>::from_fn_generic(dof, U1, |i, _| x[i]);
        let dq = OVector::<f64, M::Dof>::from_fn_generic(dof, U1, |i, _| x[n + i]);
        let (eta, deta) = (&self.n * q, &self.n * dq);
        OVector::<f64, Self::Internal>::from_fn_generic(self.internal_dim(), U1, |i, _| {
            if i < m {
                eta[i]
            } else {
                deta[i - m]
            }
        })
    }

    /// `|eta|_inf`: the internal coordinates, not their rates.
    fn internal_size(&self, w: &OVector<f64, Self::Internal>) -> f64 {
        let m = w.len() / 2;
        w.iter().take(m).fold(0.0f64, |a, v| a.max(v.abs()))
    }

    fn equilibrium(&self, c: f64) -> Result<OVector<f64, Self::Internal>, Self::Error> {
        let (eta, _) = self.equilibrium_coordinates(c)?;
        let m = eta.len();
        Ok(OVector::<f64, Self::Internal>::from_fn_generic(
            self.internal_dim(),
            U1,
            |i, _| if i < m { eta[i] } else { 0.0 },
        ))
    }

    fn internal_names(&self) -> Vec<String> {
        let eta = self.model.internal_coordinate_names().unwrap_or_else(|| {
            let names = self.model.coordinate_names();
            (0..self.n.nrows())
                .map(|i| {
                    let row: Vec<usize> = (0..self.n.ncols())
                        .filter(|&j| self.n[(i, j)] != 0.0)
                        .collect();
                    // Short combinations by name (`theta_r-theta_l`), longer ones as eta{i}.
                    if row.is_empty() || row.len() > 3 {
                        return format!("eta{i}");
                    }
                    let mut name = String::new();
                    let mut row = row;
                    // Positive terms first: theta_r-theta_l, not -theta_l+theta_r.
                    row.sort_by_key(|&j| self.n[(i, j)] < 0.0);
                    for &j in &row {
                        let c = self.n[(i, j)];
                        let sign = if c < 0.0 {
                            "-"
                        } else if name.is_empty() {
                            ""
                        } else {
                            "+"
                        };
                        let mag = c.abs();
                        if mag == 1.0 {
                            name.push_str(&format!("{sign}{}", names[j]));
                        } else {
                            name.push_str(&format!("{sign}{mag}*{}", names[j]));
                        }
                    }
                    name
                })
                .collect()
        });
        let deta: Vec<String> = eta
            .iter()
            .map(|s| {
                if s.chars().all(|c| c.is_alphanumeric() || c == '_') {
                    format!("d{s}")
                } else {
                    format!("d({s})")
                }
            })
            .collect();
        eta.into_iter().chain(deta).collect()
    }
}
