"""stinv: stable inversion for output tracking of nonlinear non-minimum-phase plants.

The Python face of the Rust library. Bring a plant as a :class:`MechanicalSystem` (strings,
numbers or sympy expressions, or ``sympy.physics.mechanics`` via
:meth:`MechanicalSystem.from_sympy`), a :class:`LinearSystem` or a python-control model, give a
reference (:class:`SepticTrajectory`, :class:`PolynomialTrajectory`,
:meth:`Trajectory.from_samples`), and get the bounded feedforward ``u_d``, the desired state,
the closed loop and accuracy figures. The default case is the paper's (H. Zhao and D. Chen,
*Tip trajectory tracking of a flexible-joint robot using stable inversion*): the
five-degree-of-freedom model (4) with the parameters of Table 1, its zero dynamics (Table 2)
and the stable inverse ``(psi_d, u_d)`` of a desired output.

Examples
--------
>>> import stinv
>>> zd = stinv.zero_dynamics()                 # Table 2
>>> zd.n_stable, zd.n_unstable
(6, 2)
>>> r = stinv.stable_inverse(dt=0.01)          # the paper's case, exact stable inverse
>>> r.converged, r.psi.shape[1]                # window sized from the zero dynamics
(True, 5)
>>> round(r.t_start, 2), round(r.t_end, 2)
(-1.26, 11.87)

Main names
----------
:class:`Robot` (the paper's robot; :class:`Parameters` stands for it too),
:class:`MechanicalSystem`, :class:`LinearSystem`, :func:`as_system`,
:class:`PaperTrajectory`, :class:`SepticTrajectory`, :class:`PolynomialTrajectory`,
:func:`zero_dynamics`, :func:`stable_inverse` (-> :class:`StableInverse`),
:func:`simulate` (-> :class:`Simulation`), :func:`reproduce`,
:func:`load_config` / :func:`parse_config`, the exceptions of :mod:`stinv.errors`, and the
figures of :mod:`stinv.plot` (needs ``pip install stinv[plot]``).
"""

from __future__ import annotations

from . import _core, errors, plot  # plot imports matplotlib only when one of its functions is called
from .config import Config, load_config, parse_config
from .errors import (
    ConfigError,
    ConvergenceError,
    DivergenceError,
    HyperbolicityError,
    IntegrationError,
    IterationCapError,
    OptionError,
    ParameterError,
    StinvError,
    TrajectoryError,
)
from .inversion import (
    INTERNAL_NAMES,
    METHODS,
    STATE_NAMES,
    DesiredState,
    LinearInverse,
    StableInverse,
    SystemInverse,
    default_options,
    stable_inverse,
)
from .linear import (
    DiscreteInverse,
    FeedforwardResult,
    LinearDesiredState,
    LinearSystem,
    LinearZeros,
    as_linear_system,
)
from .mimo import MimoDesiredState, MimoInverse, MimoLinearSystem
from .mimo_mechanical import MimoMechanicalSystem
from .preview import PreviewedInverse, PreviewInverse
from .parameters import PARAMETER_NAMES, VARIANTS, Parameters
from .mechanical import MechanicalSystem, SystemZeroDynamics
from .trajectory import (
    KINDS,
    OutputJet,
    PaperTrajectory,
    PolynomialTrajectory,
    SampledTrajectory,
    SepticTrajectory,
    SequenceTrajectory,
    Trajectory,
)
from .system import Robot, SystemTable, as_system
from .zero_dynamics import DEFAULT_HYPERBOLICITY_TOL, ZeroDynamics, zero_dynamics

from .simulate import CONTROLLERS, MimoSimulation, Simulation, reproduce, simulate
from .sweep import LogNormal, Normal, SweepResult, Uniform, sweep
from .learn import LearnResult, learn

__version__: str = _core.__version__

__all__ = [
    "__version__",
    # submodules
    "errors",
    "plot",
    # systems
    "Robot",
    "SystemTable",
    "as_system",
    # model
    "Parameters",
    "PARAMETER_NAMES",
    "VARIANTS",
    # linear plants
    "LinearSystem",
    "MimoLinearSystem",
    "MimoMechanicalSystem",
    "MimoInverse",
    "MimoDesiredState",
    "LinearInverse",
    "DiscreteInverse",
    "LinearDesiredState",
    "FeedforwardResult",
    "as_linear_system",
    "LinearZeros",
    "PreviewInverse",
    "PreviewedInverse",
    # mechanical plants from expressions
    "MechanicalSystem",
    "SystemZeroDynamics",
    "SystemInverse",
    # trajectories
    "Trajectory",
    "PaperTrajectory",
    "SepticTrajectory",
    "PolynomialTrajectory",
    "SampledTrajectory",
    "SequenceTrajectory",
    "OutputJet",
    "KINDS",
    # zero dynamics
    "zero_dynamics",
    "ZeroDynamics",
    "DEFAULT_HYPERBOLICITY_TOL",
    # stable inversion
    "stable_inverse",
    "StableInverse",
    "DesiredState",
    "default_options",
    "METHODS",
    "STATE_NAMES",
    "INTERNAL_NAMES",
    # closed loop and reproduction
    "simulate",
    "MimoSimulation",
    "Simulation",
    "CONTROLLERS",
    "reproduce",
    # robustness studies
    "sweep",
    "learn",
    "LearnResult",
    "SweepResult",
    "Normal",
    "Uniform",
    "LogNormal",
    # configuration
    "Config",
    "load_config",
    "parse_config",
    # errors
    "StinvError",
    "ParameterError",
    "TrajectoryError",
    "OptionError",
    "ConfigError",
    "HyperbolicityError",
    "ConvergenceError",
    "DivergenceError",
    "IterationCapError",
    "IntegrationError",
]
