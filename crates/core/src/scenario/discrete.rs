//! Discrete linear plants chosen at run time: the report of `stinv eig`, the inverse with its
//! baselines (`stinv invert`) and the closed loop (`stinv simulate`), as plain values.

use nalgebra::DVector;
use serde::Serialize;

use crate::config::{Config, ConfigError, ControllerKind};
use crate::inversion::InversionOptions;
use crate::linalg::split::Eigenvalue;
use crate::plants::linear::{
    Baseline, BaselineResult, DiscreteInverse, DiscreteOptions, DiscretePlant, LinearError,
};
use crate::reference::{Reference, Trajectory};

/// A discrete plant, its reference and how to show and run it.
#[derive(Debug, Clone)]
pub struct DiscreteScenario {
    /// The plant.
    pub plant: DiscretePlant,
    /// The desired output, sampled at `k dt`.
    pub trajectory: Trajectory,
    /// Inversion options (from `[solver]`: `tail_tol`, `hyperbolicity_tol`, `max_padding`).
    pub options: DiscreteOptions,
    /// A fixed output range in seconds (`[solver] window` or `padding`).
    pub window: Option<[f64; 2]>,
    /// The closed loop's controller.
    pub controller: ControllerKind,
    /// State feedback `K (x_d - x)` of the closed loop (`[controller] gains`; none: open loop).
    pub gains: Option<Vec<f64>>,
    /// The closed loop's span in seconds (`[simulation] t_start/t_end`; unset: the output range).
    pub span: [Option<f64>; 2],
}

/// What `stinv eig` reports for a discrete plant.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DiscreteSummary {
    /// `linear`.
    pub system: &'static str,
    /// The sample time.
    pub dt: f64,
    /// The delay `d` (the discrete relative degree).
    pub delay: usize,
    /// `C A^(d-1) B` (`D` for `d = 0`).
    pub gain: f64,
    /// `G(1)`, when finite.
    pub dc_gain: Option<f64>,
    /// The zeros.
    pub zeros: Vec<Eigenvalue>,
    /// The poles.
    pub poles: Vec<Eigenvalue>,
    /// Zeros inside the unit circle.
    pub stable_zeros: usize,
    /// Zeros outside it.
    pub unstable_zeros: usize,
    /// Zeros next to a pole ([`crate::zero_dynamics::cancellations`]; left out of the JSON
    /// when there are none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cancellations: Vec<crate::zero_dynamics::Cancellation>,
}

/// The inverse of a discrete plant with the baselines beside it.
#[derive(Debug, Clone)]
pub struct DiscreteReport {
    /// The inverse.
    pub inverse: DiscreteInverse<Trajectory>,
    /// The output range `[k_first, k_last]`.
    pub range: [i64; 2],
    /// `u_d[k]` over the range.
    pub u: Vec<f64>,
    /// Stable inversion first, then each [`Baseline`], fed through the plant over the range,
    /// then multirate perfect tracking control ([`DiscreteInverse::ptc`], for a sampled
    /// continuous plant).
    pub results: Vec<BaselineResult>,
    /// The baselines that cannot serve this plant, and why: `ptc` for a plant given in
    /// discrete time, an uncontrollable pair, or a continuous inverse that failed.
    pub unavailable: Vec<Unavailable>,
}

/// A baseline left out of a comparison, with the reason (the error's message).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Unavailable {
    /// The baseline's name (`ptc`).
    pub name: String,
    /// Why it cannot serve the plant.
    pub reason: String,
}

/// A closed-loop run of a discrete plant.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteRun {
    /// The controller.
    pub controller: String,
    /// `t_k`.
    pub t: Vec<f64>,
    /// `y[k]`.
    pub y: Vec<f64>,
    /// `y_d(t_k)`.
    pub yd: Vec<f64>,
    /// `u[k]`.
    pub u: Vec<f64>,
    /// `x[k]`.
    pub x: Vec<Vec<f64>>,
    /// `max |y - y_d|`.
    pub max_error: f64,
    /// The rms of `y - y_d`.
    pub rms_error: f64,
    /// `max |u|`.
    pub u_max: f64,
    /// When the input or state left `1e100` times the move, if it did.
    pub diverged_at: Option<f64>,
}

/// The options of a discrete plant's inverse from a configuration's `[solver]`, as the command
/// line and Python's `Config` both read them: `tail_tol` and `hyperbolicity_tol` as they are,
/// and `max_padding` (seconds) as a cap in samples, `ceil(max_padding / dt)`, never below the
/// discrete default of 100,000 samples (a coarse `dt` would otherwise cut the tails to a few
/// samples) and at most 5e6.
///
/// # Errors
/// [`ConfigError`] naming an invalid option.
pub fn discrete_options(
    solver: &InversionOptions,
    dt: f64,
) -> Result<DiscreteOptions, ConfigError> {
    let max_tail = (solver.max_padding / dt).ceil();
    let options = DiscreteOptions {
        tail_tol: solver.tail_tol,
        hyperbolicity_tol: solver.hyperbolicity_tol,
        max_tail_samples: if max_tail.is_finite() {
            (max_tail.max(DiscreteOptions::default().max_tail_samples as f64) as u64)
                .min(MAX_TAIL_SAMPLES)
        } else {
            MAX_TAIL_SAMPLES
        },
    };
    options.validate()?;
    Ok(options)
}

/// The largest tail cap [`discrete_options`] gives, in samples (5e6).
pub const MAX_TAIL_SAMPLES: u64 = 5_000_000;

impl DiscreteScenario {
    /// The scenario of a configuration with a discrete plant (`None` for any other).
    ///
    /// # Errors
    /// [`ConfigError`] for invalid values.
    pub fn from_config(cfg: &Config) -> Result<Option<Self>, ConfigError> {
        let Some(plant) = cfg.discrete_plant()? else {
            return Ok(None);
        };
        let trajectory = cfg.trajectory()?;
        let options = discrete_options(&cfg.solver, plant.dt())?;
        match cfg.controller.kind {
            ControllerKind::StableInversion | ControllerKind::CausalInversion => {}
            other => {
                return Err(ConfigError::Section {
                    section: "controller",
                    message: format!(
                        "controller '{other}' is not available for a discrete plant (stable-inversion or causal-inversion)"
                    ),
                })
            }
        }
        Ok(Some(Self {
            window: cfg.solver.fixed_window(&trajectory),
            plant,
            trajectory,
            options,
            controller: cfg.controller.kind,
            gains: cfg.controller.gains.clone(),
            span: [cfg.simulation.t_start, cfg.simulation.t_end],
        }))
    }

    /// The zeros, poles and delay.
    ///
    /// # Errors
    /// [`LinearError::Eigen`].
    pub fn summary(&self) -> Result<DiscreteSummary, LinearError> {
        let zeros = self.plant.zeros()?;
        let unstable = zeros.iter().filter(|z| z.re.hypot(z.im) > 1.0).count();
        let poles = self.plant.poles()?;
        let cancellations = crate::zero_dynamics::cancellations(
            &zeros,
            &poles,
            crate::zero_dynamics::CANCELLATION_TOL,
        );
        Ok(DiscreteSummary {
            system: "linear",
            dt: self.plant.dt(),
            delay: self.plant.delay(),
            gain: self.plant.normal_form().g,
            dc_gain: self.plant.dc_gain().ok(),
            stable_zeros: zeros.len() - unstable,
            unstable_zeros: unstable,
            zeros,
            poles,
            cancellations,
        })
    }

    /// The output range in samples: the fixed window, or the inverse's own.
    fn range(&self, inverse: &DiscreteInverse<Trajectory>) -> [i64; 2] {
        let dt = self.plant.dt();
        match self.window {
            Some([a, b]) => [(a / dt).ceil() as i64, (b / dt).floor() as i64],
            None => inverse.range(),
        }
    }

    /// The inverse over the output range, and the stable inverse and each baseline fed through
    /// the plant; multirate perfect tracking control when the plant samples a continuous one
    /// (else named in [`DiscreteReport::unavailable`]).
    ///
    /// # Errors
    /// As [`DiscretePlant::invert`].
    pub fn invert(&self) -> Result<DiscreteReport, LinearError> {
        let inverse = self.plant.invert(&self.trajectory, &self.options)?;
        let [k0, k1] = self.range(&inverse);
        let u = inverse.inputs(k0, k1)?;
        let mut results = vec![inverse.track("stable-inversion", k0, u.clone())?];
        for kind in Baseline::ALL {
            results.push(inverse.baseline(*kind, k0, k1)?);
        }
        let mut unavailable = Vec::new();
        match inverse.ptc(k0, k1, &InversionOptions::default()) {
            Ok(r) => results.push(r),
            Err(e) => unavailable.push(Unavailable {
                name: "ptc".into(),
                reason: e.to_string(),
            }),
        }
        Ok(DiscreteReport {
            inverse,
            range: [k0, k1],
            u,
            results,
            unavailable,
        })
    }

    /// The closed loop `u[k] = u_ff[k] + K (x_d[k] - x[k])` from rest at `y_d(t_start)`, with
    /// the stable inverse's or the causal inverse's feedforward.
    ///
    /// # Errors
    /// As [`DiscreteScenario::invert`]; [`LinearError::InvalidOption`] for gains of the wrong
    /// length or an empty span.
    pub fn simulate(&self) -> Result<DiscreteRun, LinearError> {
        let inverse = self.plant.invert(&self.trajectory, &self.options)?;
        self.simulate_on(&self.plant, &inverse)
    }

    /// [`simulate`](Self::simulate) of another plant `plant` (the true plant of a sweep's
    /// variant, of the model's order and sample time) fed `inverse`, the model's inverse,
    /// from the plant's rest at `y_d(t_start)`.
    ///
    /// # Errors
    /// As [`simulate`](Self::simulate); [`LinearError::InvalidOption`] for a plant of another
    /// order or sample time.
    pub fn simulate_on(
        &self,
        plant: &DiscretePlant,
        inverse: &DiscreteInverse<Trajectory>,
    ) -> Result<DiscreteRun, LinearError> {
        let dt = self.plant.dt();
        if plant.dt() != dt {
            return Err(LinearError::InvalidOption {
                name: "dt (plant)",
                value: plant.dt(),
                reason: "the plant must have the model's sample time",
            });
        }
        if plant.state_space().n() != self.plant.state_space().n() {
            return Err(LinearError::InvalidOption {
                name: "states (plant)",
                value: plant.state_space().n() as f64,
                reason: "the plant must have the model's number of states",
            });
        }
        let [r0, r1] = self.range(inverse);
        let k0 = self.span[0].map_or(r0, |t| (t / dt).ceil() as i64);
        let k1 = self.span[1].map_or(r1, |t| (t / dt).floor() as i64);
        if k1 < k0 {
            return Err(LinearError::InvalidOption {
                name: "t_end",
                value: k1 as f64 * dt,
                reason: "the span holds no sample",
            });
        }
        let n = self.plant.state_space().n();
        let gains = match &self.gains {
            Some(g) if g.len() != n => {
                return Err(LinearError::InvalidOption {
                    name: "gains (length)",
                    value: g.len() as f64,
                    reason: "need one gain per plant state",
                })
            }
            Some(g) => DVector::from_column_slice(g),
            None => DVector::zeros(n),
        };
        let bulk = inverse.sample(k0, k1)?;
        let (name, ff) = match self.controller {
            ControllerKind::CausalInversion => {
                let b = inverse.baseline(Baseline::Causal, k0, k1)?;
                ("causal-inversion", b.u)
            }
            _ => ("stable-inversion", bulk.u.clone()),
        };
        let ss = plant.state_space();
        let mut x = plant.rest_state(inverse.y(k0))?;
        let scale = 1e100
            * self
                .trajectory
                .rest()
                .1
                .abs()
                .max(self.trajectory.rest().0.abs())
                .max(1.0);
        let mut run = DiscreteRun {
            controller: name.to_string(),
            t: Vec::new(),
            y: Vec::new(),
            yd: Vec::new(),
            u: Vec::new(),
            x: Vec::new(),
            max_error: 0.0,
            rms_error: 0.0,
            u_max: 0.0,
            diverged_at: None,
        };
        let mut sum = 0.0;
        for (i, uff) in ff.iter().enumerate() {
            let k = k0 + i as i64;
            let xd = DVector::from_column_slice(&bulk.x[i * n..(i + 1) * n]);
            let u = uff + gains.dot(&(&xd - &x));
            let y = ss.c().dot(&x) + ss.d() * u;
            let yd = inverse.y(k);
            if !(u.is_finite() && y.is_finite()) || u.abs() > scale || x.amax() > scale {
                run.diverged_at = Some(k as f64 * dt);
                break;
            }
            let e = (y - yd).abs();
            run.max_error = run.max_error.max(e);
            run.u_max = run.u_max.max(u.abs());
            sum += e * e;
            run.t.push(k as f64 * dt);
            run.y.push(y);
            run.yd.push(yd);
            run.u.push(u);
            run.x.push(x.iter().copied().collect());
            x = ss.a() * &x + ss.b() * u;
        }
        if ff.len() < bulk.k.len() && run.diverged_at.is_none() {
            run.diverged_at = Some((k0 + ff.len() as i64) as f64 * dt);
        }
        run.rms_error = (sum / run.t.len().max(1) as f64).sqrt();
        Ok(run)
    }
}
