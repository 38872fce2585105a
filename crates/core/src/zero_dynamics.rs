//! The zero dynamics (18) of any normal-form system at a constant output: relative degree,
//! linearisation, eigenvalues (Table 2 for the robot) and the stable/unstable split
//! (23)-(24), with the plant's own poles, as one report.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, OMatrix};
use serde::Serialize;

use crate::linalg::split::{eigenvalues, Eigenvalue};
use crate::linalg::{Split, SplitError};
use crate::system::{jacobians, Jet, NormalForm, SystemError};

/// Errors of the zero-dynamics analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZeroDynamicsError {
    /// From the system.
    #[error(transparent)]
    System(#[from] SystemError),
    /// From the split.
    #[error(transparent)]
    Split(#[from] SplitError),
    /// A non-finite output value.
    #[error("output value at = {value} is not finite")]
    NonFiniteOutput {
        /// The value.
        value: f64,
    },
}

/// The zero dynamics of a system linearised at the equilibrium of `y = at`.
#[derive(Debug, Clone, PartialEq)]
pub struct ZeroDynamics<W: Dim>
where
    DefaultAllocator: Allocator<W, W>,
{
    /// The constant output of the equilibrium.
    pub at: f64,
    /// The relative degree `r`.
    pub relative_degree: usize,
    /// `d y^(r) / d u` at the equilibrium (`1/I_p` for the robot, equation (10)).
    pub decoupling: f64,
    /// The linearisation `A_eta` of (23).
    pub a: OMatrix<f64, W, W>,
    /// The split of `a`.
    pub split: Split<W>,
    /// `max |off-diagonal block of T^{-1} A T| / max |A|`.
    pub block_residual: f64,
    /// The plant's own poles: the eigenvalues of its linearisation at the rest state.
    pub poles: Vec<Eigenvalue>,
}

/// A serialisable summary (what `stinv eig --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ZeroDynamicsSummary {
    /// The system's kind (`robot`, `cart-pole`, ...).
    pub system: String,
    /// The robot's model variant (robot only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub variant: Option<String>,
    /// Output value of the equilibrium.
    pub at: f64,
    /// Relative degree.
    pub relative_degree: usize,
    /// `d y^(r) / du`.
    pub decoupling: f64,
    /// Eigenvalues of the zero dynamics (the zeros), stable first.
    pub eigenvalues: Vec<Eigenvalue>,
    /// Number of stable eigenvalues.
    pub stable: usize,
    /// Number of unstable eigenvalues.
    pub unstable: usize,
    /// 2-norm condition number of `T`.
    pub condition_number: f64,
    /// Residual of the block diagonalisation.
    pub block_residual: f64,
    /// The plant's poles at rest.
    pub poles: Vec<Eigenvalue>,
    /// The names of the internal states.
    pub internal_names: Vec<String>,
    /// Zeros within [`CANCELLATION_TOL`] of a pole: (near) pole-zero cancellations (left out of
    /// the JSON when there are none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cancellations: Vec<Cancellation>,
}

/// A zero next to a pole of the plant: a (near) pole-zero cancellation. The model is then
/// (nearly) not minimal: a mode that the input hardly moves or the output hardly sees. The
/// inverse is still the exact one of the model as given, but a near cancellation of an
/// identified model is usually an artefact, and a minimal realisation (the common factor of
/// `num` and `den` removed, python-control's `minreal`) is the better model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Cancellation {
    /// The zero (an eigenvalue of the zero dynamics).
    pub zero: Eigenvalue,
    /// The pole nearest to it.
    pub pole: Eigenvalue,
    /// `|zero - pole| / max(|zero|, |pole|)` (the magnitudes floored at `1e-6` of the largest
    /// magnitude of all zeros and poles, so that a pair at the origin compares with the rest).
    pub distance: f64,
}

/// The relative distance below which a zero and a pole are reported as a cancellation.
pub const CANCELLATION_TOL: f64 = 1e-4;

/// The (near) pole-zero cancellations: the pairs of a zero and a pole at a relative distance
/// ([`Cancellation::distance`]) of at most `tol`, the closest pairs first, every zero and every
/// pole in at most one pair.
pub fn cancellations(zeros: &[Eigenvalue], poles: &[Eigenvalue], tol: f64) -> Vec<Cancellation> {
    let mag = |e: &Eigenvalue| e.re.hypot(e.im);
    let largest = zeros.iter().chain(poles).map(mag).fold(0.0, f64::max);
    let floor = 1e-6 * largest;
    let mut pairs = Vec::new();
    for (i, z) in zeros.iter().enumerate() {
        for (k, p) in poles.iter().enumerate() {
            let d = (z.re - p.re).hypot(z.im - p.im);
            let distance = if d == 0.0 {
                0.0
            } else {
                d / mag(z).max(mag(p)).max(floor)
            };
            if distance <= tol {
                pairs.push((distance, i, k));
            }
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut zero_used, mut pole_used) = (vec![false; zeros.len()], vec![false; poles.len()]);
    let mut out = Vec::new();
    for (distance, i, k) in pairs {
        if !zero_used[i] && !pole_used[k] {
            zero_used[i] = true;
            pole_used[k] = true;
            out.push(Cancellation {
                zero: zeros[i],
                pole: poles[k],
                distance,
            });
        }
    }
    out
}

impl<W: Dim> ZeroDynamics<W>
where
    DefaultAllocator: Allocator<W> + Allocator<W, W>,
{
    /// Analyse the zero dynamics of `system` at the constant output `at`, with the relative
    /// hyperbolicity tolerance `tol`.
    ///
    /// # Errors
    /// [`ZeroDynamicsError`], e.g. [`SplitError::NotHyperbolic`] naming the eigenvalue.
    pub fn new<S>(system: &S, at: f64, tol: f64) -> Result<Self, ZeroDynamicsError>
    where
        S: NormalForm<Internal = W>,
        DefaultAllocator: Allocator<S::State> + Allocator<S::State, S::State>,
    {
        if !at.is_finite() {
            return Err(ZeroDynamicsError::NonFiniteOutput { value: at });
        }
        let a = system.linearisation(at).map_err(SystemError::new)?;
        let split = Split::new(&a, tol)?;
        let block_residual = split.off_diagonal_residual(&a);
        let decoupling = system.decoupling(at).map_err(SystemError::new)?;
        let r = system.relative_degree();
        let w = system.equilibrium(at).map_err(SystemError::new)?;
        let jet = Jet::constant(at, r);
        let (_, u) = system.internal(&w, &jet).map_err(SystemError::new)?;
        let x = system.full_state(&w, &jet);
        let (ax, _) = jacobians(system, &x, u).map_err(SystemError::new)?;
        let mut poles = eigenvalues(&ax)?;
        poles.sort_by(|p, q| p.re.total_cmp(&q.re).then(q.im.total_cmp(&p.im)));
        Ok(Self {
            at,
            relative_degree: r,
            decoupling,
            a,
            split,
            block_residual,
            poles,
        })
    }

    /// The serialisable summary, with the system's kind, variant and internal state names.
    pub fn summary(
        &self,
        system: &str,
        variant: Option<&str>,
        internal_names: Vec<String>,
    ) -> ZeroDynamicsSummary {
        ZeroDynamicsSummary {
            system: system.to_string(),
            variant: variant.map(str::to_string),
            at: self.at,
            relative_degree: self.relative_degree,
            decoupling: self.decoupling,
            eigenvalues: self.split.eigenvalues.clone(),
            stable: self.split.n_stable,
            unstable: self.split.n_unstable(),
            condition_number: crate::linalg::split::condition_number(&self.split.t),
            block_residual: self.block_residual,
            poles: self.poles.clone(),
            internal_names,
            cancellations: cancellations(&self.split.eigenvalues, &self.poles, CANCELLATION_TOL),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(re: f64, im: f64) -> Eigenvalue {
        Eigenvalue { re, im }
    }

    #[test]
    fn cancellations_pair_each_zero_with_its_nearest_pole() {
        // (s - 1.00005)(s + 3) / ((s - 1)(s + 2)(s + 5)): the zero at 1.00005 is 5e-5 from the
        // pole at 1 (relative to 1.00005); -3 is a third away from -2.
        let zeros = [e(-3.0, 0.0), e(1.00005, 0.0)];
        let poles = [e(-5.0, 0.0), e(-2.0, 0.0), e(1.0, 0.0)];
        let c = cancellations(&zeros, &poles, CANCELLATION_TOL);
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].pole, e(1.0, 0.0));
        assert!((c[0].distance - 0.00005 / 1.00005).abs() < 1e-15);
        // A complex pair against its twin, one pole for each zero.
        let zeros = [e(-1.0, 700.0), e(-1.0, -700.0)];
        let poles = [e(-1.0, 700.01), e(-1.0, -700.01), e(0.0, 0.0)];
        let c = cancellations(&zeros, &poles, CANCELLATION_TOL);
        assert_eq!(c.len(), 2);
        assert!(c[0].pole != c[1].pole);
        // A double zero at the origin against a single integrator: one cancellation.
        let c = cancellations(
            &[e(0.0, 0.0), e(0.0, 0.0)],
            &[e(0.0, 0.0), e(-1.0, 0.0)],
            1e-4,
        );
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].distance, 0.0);
        // The closest pairs first: zeros 1 and 1.0001 against poles 0.99995 and 1.00001: 1 with
        // 1.00001 (1e-5) first; then 1.0001 is 1.5e-4 from the pole left, not a cancellation.
        let c = cancellations(
            &[e(1.0, 0.0), e(1.0001, 0.0)],
            &[e(0.99995, 0.0), e(1.00001, 0.0)],
            1e-4,
        );
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!((c[0].zero, c[0].pole), (e(1.0, 0.0), e(1.00001, 0.0)));
        // None where none are near.
        assert!(cancellations(&[e(2.0, 0.0)], &[e(1.0, 0.0)], CANCELLATION_TOL).is_empty());
    }
}
