//! The boundary value problem (19)-(20) in split coordinates: the validated inputs, the splits
//! of the zero dynamics at both rests, the window, the boundary conditions and the tails
//! outside the window. Its sweeps (the paper's steps 2 and 3) are in `half_sweep.rs`.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DVector, DefaultAllocator, Dim, OVector, U1};

use super::error::InversionError;
use super::note::{add_note, stiff_note, SPECTRAL_HINT};
use super::options::{Integrator, InversionOptions, Method, STIFF};
use super::solution::{Half, Tail};
use crate::integrate::Options;
use crate::linalg::{Split, SplitError};
use crate::reference::{check_reference, integration_breakpoints, Reference};
use crate::system::{NormalForm, SystemError, ZeroDynamicsSplitError, MAX_ORDER};

/// The ratio `atol / rtol` of the default tolerances, the loosest the continuation allows.
const ATOL_PER_RTOL: f64 = 1e-2;

/// Which half of the split coordinates a sweep integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// `z1`, forward in time.
    Stable,
    /// `z2`, backward in time.
    Unstable,
}

impl Part {
    /// The sweep's name in errors: `"forward"` or `"backward"`.
    pub(crate) fn sweep_name(self) -> &'static str {
        match self {
            Part::Stable => "forward",
            Part::Unstable => "backward",
        }
    }
}

/// The boundary value problem (19)-(20) in split coordinates, ready for sweeps: the paper's
/// steps 2 and 3 as methods, so that they can be run (and benchmarked) one at a time.
pub struct PicardProblem<'a, S: NormalForm, R: ?Sized>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    pub(crate) system: &'a S,
    pub(crate) reference: &'a R,
    /// The method solved with: `opts.method`, with [`Method::Auto`] resolved
    /// ([`Method::resolve`]).
    pub(crate) method: Method,
    /// `max |lambda|` over the zero dynamics' eigenvalues at both rests.
    pub(crate) fastest: f64,
    pub(crate) integrator: Integrator,
    pub(crate) order: usize,
    pub(crate) split0: Split<S::Internal>,
    pub(crate) split1: Split<S::Internal>,
    pub(crate) w0: OVector<f64, S::Internal>,
    pub(crate) w1: OVector<f64, S::Internal>,
    /// Exact method: `z2(tb) = K z1(tb) + k0`.
    pub(crate) end_map: Option<(DMatrix<f64>, DVector<f64>)>,
    /// The split coordinates of the final equilibrium, `T0^{-1} (w1* - w0*)`.
    pub(crate) z_end: OVector<f64, S::Internal>,
    pub(crate) breaks: Vec<f64>,
    pub(crate) window: [f64; 2],
    pub(crate) note: Option<String>,
    /// Where results are shown by default: the window, or for exact tails the transition
    /// padded until the tails have decayed to `tail_tol`.
    pub(crate) output_window: [f64; 2],
    /// The stable part at the window's start (`None`: zero, the rest before the move).
    pub(crate) start: Option<DVector<f64>>,
    pub(crate) bound: f64,
    pub(crate) tol: f64,
    pub(crate) small: f64,
    base: Options,
}

/// A stable part given at the window's start instead of the rest: `z1(time) = z1` in the
/// split coordinates at the start output (the receding horizon carries it from one block to
/// the next, [`receding_horizon`](crate::preview::receding_horizon)). The solution is then
/// meaningful inside the window only: its tail before the start (and `tail_start`) assume the
/// rest before the window, which a window starting inside the move does not have.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Start {
    /// The window's start (s), which may lie inside the transition.
    pub(crate) time: f64,
    /// The stable coordinates `z1` there (`n_stable` of them).
    pub(crate) z1: DVector<f64>,
}

/// The smallest nonzero move the tolerances are scaled to.
const MIN_MOVE: f64 = 1e-280;

/// The split of the zero dynamics at the constant output `c`.
fn split_at<S: NormalForm>(
    system: &S,
    c: f64,
    tol: f64,
) -> Result<Split<S::Internal>, InversionError>
where
    DefaultAllocator: Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    system.zero_dynamics_split(c, tol).map_err(|e| match e {
        ZeroDynamicsSplitError::System(e) => SystemError::new(e).into(),
        ZeroDynamicsSplitError::Split(error) => InversionError::Split { at: c, error },
    })
}

impl<'a, S, R> PicardProblem<'a, S, R>
where
    S: NormalForm,
    R: Reference + ?Sized,
    DefaultAllocator:
        Allocator<S::State> + Allocator<S::Internal> + Allocator<S::Internal, S::Internal>,
{
    /// Validate the inputs, split the zero dynamics at the start and the final output, and
    /// size the window.
    ///
    /// # Errors
    /// [`InversionError`] for invalid options, window or reference (not smooth enough for the
    /// system's relative degree, or a move too small to resolve), non-hyperbolic or mismatched
    /// splits of the zero dynamics, zero dynamics too slow for the automatic window, or a
    /// failed evaluation of the system.
    pub fn new(
        system: &'a S,
        reference: &'a R,
        opts: &InversionOptions,
    ) -> Result<Self, InversionError> {
        Self::with_start(system, reference, opts, None)
    }

    /// [`new`](Self::new) with the stable part given at the window's start (`start.time`,
    /// which replaces the start of `opts.window` and may lie inside the transition) instead
    /// of zero. The window's end must be given (`opts.window`).
    ///
    /// # Errors
    /// As [`new`](Self::new); [`InversionError::InvalidOption`] for a start without a window
    /// end, a start time not finite or not before the window's end, a `z1` of the wrong size
    /// or not finite, or the paper's method (whose stable sweep starts at `t0`).
    pub(crate) fn with_start(
        system: &'a S,
        reference: &'a R,
        opts: &InversionOptions,
        start: Option<Start>,
    ) -> Result<Self, InversionError> {
        opts.validate()?;
        let bad_start = |value: f64, reason: &'static str| InversionError::InvalidOption {
            name: "start",
            value,
            reason,
        };
        let opts = &match (&start, opts.window) {
            (None, _) => *opts,
            (Some(_), None) => {
                return Err(bad_start(
                    f64::NAN,
                    "a stable part given at the start needs the window's end",
                ))
            }
            (Some(s), Some([_, tb])) => {
                if !(s.time.is_finite() && s.time < tb) {
                    return Err(bad_start(
                        s.time,
                        "the start must be finite and before the window's end",
                    ));
                }
                // The window is checked against the transition as if it started at its own
                // start; the given stable part then moves the start (below).
                let (t0, _) = reference.transition();
                InversionOptions {
                    window: Some([s.time.min(t0), tb]),
                    ..*opts
                }
            }
        };
        let order = system.relative_degree();
        if order > MAX_ORDER {
            return Err(InversionError::RelativeDegree {
                order,
                max: MAX_ORDER,
            });
        }
        check_reference(reference, order)?;
        let (t0, tf) = reference.transition();
        let (c0, c1) = reference.rest();
        // Absolute tolerances hold for moves of 1 or more and shrink with smaller moves,
        // whose solutions are proportionally smaller; the divergence bound grows with larger ones.
        let move_size = (c1 - c0).abs();
        // Below 1e-280 the absolute tolerances would reach the subnormal range.
        if move_size > 0.0 && move_size < MIN_MOVE {
            return Err(crate::reference::ReferenceError::OutOfRange {
                name: "height",
                value: c1 - c0,
                reason: "net moves (y_end - y_start) below 1e-280 are not resolved in f64 (scale the output)",
            }
            .into());
        }
        // A reference that comes back to where it started (no net move) is scaled as a move of
        // 1: its excursion, not its net move, sets the size of the solution.
        let small = if move_size == 0.0 {
            1.0
        } else {
            move_size.clamp(MIN_MOVE, 1.0)
        };
        let split0 = split_at(system, c0, opts.hyperbolicity_tol)?;
        // Linear zero dynamics have one linearisation: one split serves both rests.
        let split1 = if system.linear_zero_dynamics().is_some() {
            split0.clone()
        } else {
            split_at(system, c1, opts.hyperbolicity_tol)?
        };
        let ns = split0.n_stable;
        if split1.n_stable != ns {
            return Err(InversionError::SplitMismatch {
                start: ns,
                end: split1.n_stable,
            });
        }
        let w0 = system.equilibrium(c0).map_err(SystemError::new)?;
        let w1 = system.equilibrium(c1).map_err(SystemError::new)?;
        let (window, note, output_window) = match opts.fixed_window(reference) {
            Some(w) => (w, None, w),
            None => {
                let (w, note) = auto_window(&split0, &split1, t0, tf, opts);
                if system.exact_tails() {
                    // Linear: the tails are exact, the transition is the whole problem; the
                    // padded window is where the output shows the tails. A margin of 1 % keeps
                    // the derivative jumps at t0 and tf off the window's ends (one-sided
                    // evaluation inside the sweeps and the replay).
                    let margin = 0.01 * (tf - t0);
                    ([t0 - margin, tf + margin], note, w)
                } else {
                    (w, note, w)
                }
            }
        };
        if opts.fixed_window(reference).is_none() && !system.exact_tails() {
            slow_zero_dynamics(&split0, c0, true, opts)?;
            slow_zero_dynamics(&split1, c1, false, opts)?;
        }
        let [ta, tb] = window;
        if !(ta <= t0 && tb >= tf && ta < tb) {
            return Err(InversionError::InvalidWindow {
                t_start: ta,
                t_end: tb,
                t0,
                tf,
            });
        }
        let nw = w0.len();
        let defective = |at: f64| InversionError::Split {
            at,
            error: SplitError::Defective {
                condition: f64::INFINITY,
            },
        };
        let dw = DVector::from_fn(nw, |i, _| w0[i] - w1[i]);
        let z_end_full = &split0.t_inv * (&w1 - &w0);
        // End condition of the exact method: L_u(c1) (w(tb) - w*(c1)) = 0 with
        // w = w0 + T1 z1 + T2 z2  =>  z2(tb) = K z1(tb) + k0.
        // The stiffness max |lambda| (tf - t0) decides what `Method::Auto` stands for.
        let fastest = split0
            .eigenvalues
            .iter()
            .chain(&split1.eigenvalues)
            .map(|e| e.re.hypot(e.im))
            .fold(0.0f64, f64::max);
        let stiffness = fastest * (tf - t0);
        let linear = system.linear_zero_dynamics().is_some();
        let method = match opts.method {
            Method::Auto if linear => Method::Modal,
            other => other.resolve(system.exact_tails(), stiffness),
        };
        if method == Method::Modal && !linear {
            return Err(InversionError::NotLinear {
                kind: system.kind().to_string(),
            });
        }
        // The exponential convolution's tails are exact wherever its window ends: its pieces
        // (of length 1 / (2 |s|max)) span the transition with 1 % margins, and a window given
        // is where the results are shown.
        let (window, output_window) =
            if method == Method::Modal && opts.fixed_window(reference).is_some() && tf > t0 {
                let margin = 0.01 * (tf - t0);
                ([(t0 - margin).max(ta), (tf + margin).min(tb)], window)
            } else {
                (window, output_window)
            };
        let (window, output_window, start) = match start {
            None => (window, output_window, None),
            Some(s) => {
                match method {
                    Method::Paper => {
                        return Err(bad_start(
                            s.time,
                            "the paper's method starts its stable sweep at t0: use exact, spectral or auto",
                        ))
                    }
                    // Linear zero dynamics: the stable part at any time is the causal
                    // convolution of the past, which the whole window computes exactly.
                    Method::Modal => {
                        return Err(bad_start(
                            s.time,
                            "the exponential convolution solves the whole window (no carried stable part)",
                        ))
                    }
                    Method::Auto | Method::Exact | Method::Spectral => {}
                }
                if s.z1.len() != ns || s.z1.iter().any(|v| !v.is_finite()) {
                    return Err(bad_start(
                        s.z1.len() as f64,
                        "z1 must hold one finite value per stable coordinate",
                    ));
                }
                ([s.time, window[1]], [s.time, output_window[1]], Some(s.z1))
            }
        };
        let mut note = note;
        if matches!(method, Method::Exact | Method::Paper) && stiffness > STIFF {
            add_note(&mut note, stiff_note(fastest, tf - t0, SPECTRAL_HINT));
        }
        let end_map = match method {
            Method::Paper => None,
            Method::Auto | Method::Exact | Method::Spectral | Method::Modal => {
                let lu = split1.unstable_rows();
                let t1 = DMatrix::from_fn(nw, ns, |i, j| split0.t[(i, j)]);
                let t2 = DMatrix::from_fn(nw, nw - ns, |i, j| split0.t[(i, ns + j)]);
                let m_inv = (&lu * &t2).try_inverse().ok_or_else(|| defective(c1))?;
                Some((-&m_inv * (&lu * &t1), -&m_inv * (&lu * dw)))
            }
        };
        // The paper's method: z2 = (unstable coordinates of the final equilibrium) from tf on.
        let z_end =
            OVector::<f64, S::Internal>::from_fn_generic(w0.shape_generic().0, U1, |i, _| {
                if i < ns {
                    0.0
                } else {
                    z_end_full[i]
                }
            });
        Ok(Self {
            system,
            reference,
            method,
            fastest,
            integrator: opts.integrator.resolve(method),
            order,
            split0,
            split1,
            w0,
            w1,
            end_map,
            z_end,
            breaks: integration_breakpoints(reference, order),
            window,
            note,
            output_window,
            start,
            // A linear plant's zero dynamics are linear: its sweeps and its collocation solve
            // cannot diverge, and the size of its internal state (in the user's units, not
            // the output's) says nothing about a failure.
            bound: if system.exact_tails() {
                f64::INFINITY
            } else {
                opts.divergence_bound * move_size.max(1.0)
            },
            tol: opts.tol * small,
            small,
            base: Options {
                rtol: opts.rtol,
                atol: opts.atol * small,
                max_steps: opts.max_steps,
                dense: true,
                ..Options::default()
            },
        })
    }

    /// The exact method's end condition `z2(t_end) = K z1(t_end) + k0` as `(K, k0)` (`None`
    /// for the paper's method).
    pub(crate) fn end_map(&self) -> Option<(DMatrix<f64>, DVector<f64>)> {
        self.end_map.clone()
    }

    /// Number of stable coordinates `z1`.
    pub fn n_stable(&self) -> usize {
        self.split0.n_stable
    }

    /// The window `[t_start, t_end]` of the sweeps.
    pub fn window(&self) -> [f64; 2] {
        self.window
    }

    /// Where results are shown by default: the window, except for a plant with exact tails
    /// (linear), whose window is the transition (with 1 % margins) and whose output range extends it until the
    /// tails have decayed to `tail_tol`.
    pub fn output_window(&self) -> [f64; 2] {
        self.output_window
    }

    /// The integrator options at relative tolerance `rtol`: the absolute tolerance scaled
    /// alike, but never looser than `ATOL_PER_RTOL * rtol` (scaled to the move) where the
    /// requested pair has a larger ratio (a tight `rtol` with the default `atol` would otherwise
    /// loosen `atol` to 1e-4 at the continuation's start, and to 1e12 for `rtol = 1e-30`).
    pub fn options_at(&self, rtol: f64) -> Options {
        let loosened = self.base.atol * rtol / self.base.rtol;
        let cap = (ATOL_PER_RTOL * rtol * self.small).max(self.base.atol);
        Options {
            rtol,
            atol: loosened.min(cap),
            ..self.base
        }
    }

    /// `(backward from, backward to, forward from, forward to)`.
    pub(crate) fn spans(&self) -> (f64, f64, f64, f64) {
        let [ta, tb] = self.window;
        let (t0, tf) = self.reference.transition();
        match self.method {
            Method::Paper => (tf, ta, t0, tb),
            Method::Auto | Method::Exact | Method::Spectral | Method::Modal => (tb, ta, ta, tb),
        }
    }

    /// A zero half of the right dimension.
    pub fn zero_half(&self) -> Half<S::Internal> {
        Half::zero(self.w0.shape_generic().0)
    }

    /// The tails outside the window, from the solution's values at its edges.
    pub(crate) fn tails(
        &self,
        w_start: &OVector<f64, S::Internal>,
        w_end: &OVector<f64, S::Internal>,
    ) -> (Tail, Tail) {
        let [ta, tb] = self.window;
        let to_d = |v: &OVector<f64, S::Internal>| DVector::from_fn(v.len(), |i, _| v[i]);
        // Before: the unstable coordinates at the start output.
        let z0 = &self.split0.t_inv * (w_start - &self.w0);
        let ns0 = self.split0.n_stable;
        let before = Tail {
            w_eq: to_d(&self.w0),
            basis: self.split0.unstable_columns(),
            block: self.split0.unstable_block(),
            sizes: self.split0.unstable_blocks().to_vec(),
            z: DVector::from_fn(self.split0.n_unstable(), |i, _| z0[ns0 + i]),
            edge: ta,
        };
        // After: the stable coordinates at the final output.
        let z1 = &self.split1.t_inv * (w_end - &self.w1);
        let after = Tail {
            w_eq: to_d(&self.w1),
            basis: self.split1.stable_columns(),
            block: self.split1.stable_block(),
            sizes: self.split1.stable_blocks().to_vec(),
            z: DVector::from_fn(self.split1.n_stable, |i, _| z1[i]),
            edge: tb,
        };
        (before, after)
    }
}

/// [`InversionError::SlowZeroDynamics`] if the slowest unstable eigenvalue of `split` (`before`
/// the move) or its slowest stable one (after it) decays by less than half over `max_padding`.
fn slow_zero_dynamics<D: Dim>(
    split: &Split<D>,
    at: f64,
    before: bool,
    opts: &InversionOptions,
) -> Result<(), InversionError>
where
    DefaultAllocator: Allocator<D, D>,
{
    let slowest = split
        .eigenvalues
        .iter()
        .filter(|e| if before { e.re > 0.0 } else { e.re < 0.0 })
        .min_by(|a, b| a.re.abs().total_cmp(&b.re.abs()));
    match slowest {
        Some(e) if e.re.abs() * opts.max_padding < std::f64::consts::LN_2 => {
            Err(InversionError::SlowZeroDynamics {
                at,
                re: e.re,
                im: e.im,
                max_padding: opts.max_padding,
                needed: (1.0 / opts.tail_tol).ln() / e.re.abs(),
            })
        }
        _ => Ok(()),
    }
}

/// The automatic window: the transition padded by the decay times of the slowest unstable
/// mode at the start and the slowest stable mode at the end, capped.
fn auto_window<D: Dim>(
    split0: &Split<D>,
    split1: &Split<D>,
    t0: f64,
    tf: f64,
    opts: &InversionOptions,
) -> ([f64; 2], Option<String>)
where
    DefaultAllocator: Allocator<D, D>,
{
    let decay = (1.0 / opts.tail_tol).ln();
    let mut notes = Vec::new();
    let mut pad = |rate: Option<f64>, side: &str, kind: &str| -> f64 {
        let Some(rate) = rate else { return 0.0 };
        let need = decay / rate;
        if need > opts.max_padding {
            notes.push(format!(
                "the {side} padding is capped at max_padding = {} s: the slowest {kind} zero-dynamics eigenvalue (|Re| = {rate:.4e}) needs {need:.4e} s for tails below tail_tol = {:e}; the tail there is about {:.1e} of its size at the transition (raise max_padding or give window = [a, b])",
                opts.max_padding,
                opts.tail_tol,
                (-rate * opts.max_padding).exp()
            ));
            opts.max_padding
        } else {
            need
        }
    };
    let before = pad(split0.slowest_unstable_rate(), "start", "unstable");
    let after = pad(split1.slowest_stable_rate(), "end", "stable");
    let note = (!notes.is_empty()).then(|| notes.join("; "));
    ([t0 - before, tf + after], note)
}
