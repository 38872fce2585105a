//! The controllers: the control law (25) with the stable inverse, plain PD feedback, and
//! classical (causal) inversion.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::NC;
use crate::inversion::{EvalHint, StableInverse};
use crate::model::{Robot, NW, NX};
use crate::system::NormalForm;
use crate::trajectory::Trajectory;

/// A feedback law for the robot: `u` from the time, the plant state and the controller's state.
pub trait Controller {
    /// The controller's name (`stable-inversion`, `pd`, ...).
    fn name(&self) -> &'static str;

    /// The input `u` and the derivative of the controller state at `(t, x, c)`.
    /// A non-finite `u` ends the simulation with an error.
    fn evaluate(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        c: &SVector<f64, NC>,
    ) -> (f64, SVector<f64, NC>);

    /// `true` if [`evaluate`](Controller::evaluate) ignores the controller state `c` and
    /// always returns a zero state derivative (a memoryless law). The closed loop's Jacobian
    /// then has a zero controller-state block, which the RODAS4 integration of
    /// [`simulate`](super::simulate) exploits (fewer finite differences). A wrong `true`
    /// gives a wrong Jacobian (lost accuracy and stability of the Rosenbrock method), so the
    /// default is `false`.
    fn is_static(&self) -> bool {
        false
    }

    /// The controller state at the start time.
    fn initial_state(&self, _t0: f64) -> SVector<f64, NC> {
        SVector::<f64, NC>::zeros()
    }

    /// The desired output the controller tracks.
    fn trajectory(&self) -> &Trajectory;

    /// The desired output at `t`.
    fn reference(&self, t: f64) -> f64 {
        self.trajectory().eval(t).y
    }
}

/// PD gains of (25) on the rotor angle relative to the platform, `theta_r - theta_p`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PdGains {
    /// `a_p` (N m/rad); the paper's 30300.
    pub ap: f64,
    /// `a_d` (N m s/rad); the paper's 1616.
    pub ad: f64,
}

impl Default for PdGains {
    fn default() -> Self {
        Self {
            ap: 30300.0,
            ad: 1616.0,
        }
    }
}

impl PdGains {
    /// `a_p [(theta_r - theta_p)_d - (theta_r - theta_p)] + a_d [rate error]`.
    #[inline]
    pub fn feedback(&self, desired: (f64, f64), x: &SVector<f64, NX>) -> f64 {
        let rel = x[3] - x[4];
        let rel_rate = x[8] - x[9];
        self.ap * (desired.0 - rel) + self.ad * (desired.1 - rel_rate)
    }
}

/// The control law (25): `u = u_d + a_p [(theta_r - theta_p)_d - (theta_r - theta_p)] + a_d [..]'`,
/// with `u_d` and the desired state from a stable inverse.
#[derive(Debug, Clone)]
pub struct StableInversionControl {
    inverse: StableInverse<Robot, NW, NX>,
    gains: PdGains,
    feedforward: bool,
    hint: EvalHint,
    /// The time-only part of the law at the last time evaluated: `(t, u_d, desired)`.
    /// Finite-difference Jacobians evaluate the law at one `t` for many states.
    last: Option<(f64, f64, (f64, f64))>,
}

impl StableInversionControl {
    /// Law (25) with a stable inverse and gains.
    pub fn new(inverse: StableInverse<Robot, NW, NX>, gains: PdGains) -> Self {
        Self {
            inverse,
            gains,
            feedforward: true,
            hint: EvalHint::default(),
            last: None,
        }
    }

    /// Without the feedback (gains zero): the open-loop replay of the inverse.
    pub fn feedforward_only(inverse: StableInverse<Robot, NW, NX>) -> Self {
        Self::new(inverse, PdGains { ap: 0.0, ad: 0.0 })
    }

    /// The inverse it uses.
    pub fn inverse(&self) -> &StableInverse<Robot, NW, NX> {
        &self.inverse
    }
}

impl Controller for StableInversionControl {
    fn name(&self) -> &'static str {
        "stable-inversion"
    }

    /// `c` is not used and `dc = 0`.
    fn is_static(&self) -> bool {
        true
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        _c: &SVector<f64, NC>,
    ) -> (f64, SVector<f64, NC>) {
        let zero = SVector::<f64, NC>::zeros();
        let (ud, desired) = match self.last {
            Some((tl, ud, desired)) if tl == t => (ud, desired),
            _ => match self.inverse.eval_hint(t, &mut self.hint) {
                Ok(p) => {
                    let desired = (p.x[3] - p.x[4], p.x[8] - p.x[9]);
                    self.last = Some((t, p.u, desired));
                    (p.u, desired)
                }
                Err(_) => return (f64::NAN, zero),
            },
        };
        let ff = if self.feedforward { ud } else { 0.0 };
        (ff + self.gains.feedback(desired, x), zero)
    }

    fn trajectory(&self) -> &Trajectory {
        &self.inverse.trajectory
    }
}

/// PD feedback of (25) with the output reference as its set point and no feed-forward:
/// `u = a_p (y_d - (theta_r - theta_p)) + a_d (y_d' - (theta_r' - theta_p'))`.
#[derive(Debug, Clone, Copy)]
pub struct PdFeedback {
    trajectory: Trajectory,
    gains: PdGains,
}

impl PdFeedback {
    /// PD on the output reference.
    pub fn new(trajectory: Trajectory, gains: PdGains) -> Self {
        Self { trajectory, gains }
    }
}

impl Controller for PdFeedback {
    fn name(&self) -> &'static str {
        "pd"
    }

    /// `c` is not used and `dc = 0`.
    fn is_static(&self) -> bool {
        true
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        _c: &SVector<f64, NC>,
    ) -> (f64, SVector<f64, NC>) {
        let yd = self.trajectory.eval(t);
        (
            self.gains.feedback((yd.y, yd.dy), x),
            SVector::<f64, NC>::zeros(),
        )
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
}

/// Classical (causal) inversion: the reference dynamics (16) integrated forward in time from
/// rest at the start time (controller state `c = w`), its input fed forward together with the
/// PD feedback of (25) on its desired state. For a non-minimum-phase system `w` grows without
/// bound.
#[derive(Debug, Clone, Copy)]
pub struct CausalInversion {
    model: Robot,
    trajectory: Trajectory,
    gains: PdGains,
}

impl CausalInversion {
    /// Causal inversion of `model` along `trajectory`, with PD gains.
    pub fn new(model: Robot, trajectory: Trajectory, gains: PdGains) -> Self {
        Self {
            model,
            trajectory,
            gains,
        }
    }
}

impl Controller for CausalInversion {
    fn name(&self) -> &'static str {
        "causal-inversion"
    }

    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        x: &SVector<f64, NX>,
        c: &SVector<f64, NC>,
    ) -> (f64, SVector<f64, NC>) {
        let yd = self.trajectory.eval(t);
        match self.model.internal(c, &yd) {
            Ok((dw, u)) => {
                let xd = self.model.full_state(c, &yd);
                let desired = (xd[3] - xd[4], xd[8] - xd[9]);
                (u + self.gains.feedback(desired, x), dw)
            }
            Err(_) => (f64::NAN, SVector::<f64, NC>::zeros()),
        }
    }

    fn initial_state(&self, _t0: f64) -> SVector<f64, NC> {
        self.model.equilibrium(self.trajectory.y_start())
    }

    fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
}

/// The linearisation at rest (`y = c`) of the plant under the PD part of (25) (the set point
/// and the feed-forward only shift the equilibrium; the Jacobian does not depend on them): `A_cl = d/dx f(x, -a_p (theta_r - theta_p) - a_d (theta_r' - theta_p'))`, by automatic
/// differentiation. Its eigenvalues decide local stability of the closed loop.
///
/// # Errors
/// [`crate::model::ModelError`] if the model cannot be evaluated.
pub fn closed_loop_matrix(
    plant: &Robot,
    gains: PdGains,
    c: f64,
) -> Result<SMatrix<f64, NX, NX>, crate::model::ModelError> {
    use num_dual::Dual64;
    let mut a = SMatrix::<f64, NX, NX>::zeros();
    let x0 = crate::model::from_normal(c, 0.0, &plant.equilibrium(c));
    for j in 0..NX {
        let xd: [Dual64; NX] =
            std::array::from_fn(|i| Dual64::new(x0[i], if i == j { 1.0 } else { 0.0 }));
        let psi = [xd[0], xd[1], xd[2], xd[3], xd[4]];
        let dpsi = [xd[5], xd[6], xd[7], xd[8], xd[9]];
        let u = -((xd[3] - xd[4]) * gains.ap) - (xd[8] - xd[9]) * gains.ad;
        let acc = plant.accelerations(&psi, &dpsi, u)?;
        for i in 0..5 {
            a[(i, j)] = dpsi[i].eps;
            a[(5 + i, j)] = acc[i].eps;
        }
    }
    Ok(a)
}
