"""Type stubs of the extension module ``stinv._core`` (crates/py): conversions and delegation
to the Rust library. Use the ``stinv`` package, which wraps these."""

from collections.abc import Callable, Mapping
from os import PathLike
from typing import Any, Final, Literal

import numpy as np
import numpy.typing as npt

__version__: Final[str]
PARAMETER_NAMES: Final[tuple[str, ...]]
METHODS: Final[tuple[str, ...]]
INTEGRATORS: Final[tuple[str, ...]]
SIM_INTEGRATORS: Final[tuple[str, ...]]
CONTROLLERS: Final[tuple[str, ...]]
VARIANTS: Final[tuple[str, ...]]
SYSTEM_KINDS: Final[tuple[str, ...]]
TRAJECTORY_KINDS: Final[tuple[str, ...]]
ROBOT_STATE_NAMES: Final[tuple[str, ...]]
ROBOT_INTERNAL_NAMES: Final[tuple[str, ...]]
DEFAULT_HYPERBOLICITY_TOL: Final[float]

# The exceptions it raises are declared in stinv/errors.py (stinv.ParameterError, ...).
EXIT_STATUS: Final[dict[str, int]]
"""The command line's exit status by exception class name (``"ParameterError": 2``, ...)."""

# -- model --------------------------------------------------------------------------------

Variant = Literal["printed", "lagrangian"]
Kind = Literal["paper", "septic", "polynomial", "samples"]
TrajectorySpec = dict[str, Any]
"""A trajectory as the TOML ``[trajectory]`` table: ``kind`` and its fields (``t0, tf, start,
height``; ``smoothness``; ``times, values, degree, smoothing``); the tuple
``(kind, t0, tf, start, height)`` is accepted too."""
Method = Literal["exact", "paper", "spectral", "modal"]
FloatArray = npt.NDArray[np.float64]

def default_parameters() -> dict[str, float]: ...
def check_parameters(overrides: Mapping[str, float] | None = None, variant: str = "printed") -> dict[str, float]: ...

# -- trajectories -------------------------------------------------------------------------

class CompiledTrajectory:
    """A validated trajectory, compiled once (a spline fitted once, for samples)."""
    def jet(self, t: FloatArray) -> FloatArray:
        """``[y, y', y'', y''']`` at each time: an ``(n, 4)`` array."""

def compile_trajectory(trajectory: TrajectorySpec | CompiledTrajectory) -> tuple[CompiledTrajectory, dict[str, Any]]:
    """The compiled trajectory and its resolved fields (samples smoothed, as arrays) plus
    ``rest`` (start, end values), ``transition`` (t0, tf) and ``continuity`` (k of C^k)."""

# -- systems ------------------------------------------------------------------------------

class System:
    """Any continuous plant, type-erased (the core's ``Arc<dyn DynSystem>``): built once by a
    factory (:meth:`robot`, :meth:`table`, or the ``system`` of a :class:`MechanicalSystem` or
    continuous :class:`LinearSystem`) and reused by every analysis, inverse and closed loop."""

    @staticmethod
    def robot(parameters: Mapping[str, float] | None = None, variant: str = "printed") -> System:
        """The paper's robot: Table 1 with the overrides, validated."""
    @staticmethod
    def table(table: Mapping[str, Any], plant: Mapping[str, float] | None = None) -> System:
        """The plant of a ``[system]`` table (any continuous kind); ``plant``: the parameter
        overrides of a ``[plant]`` table (the simulated plant of a mismatch)."""
    @property
    def kind(self) -> str: ...
    @property
    def variant(self) -> str | None: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def internal_names(self) -> list[str]: ...
    @property
    def nstates(self) -> int: ...
    @property
    def ninternal(self) -> int: ...
    @property
    def relative_degree(self) -> int: ...
    def rhs(self, x: list[float], u: float) -> list[float]: ...
    def zero_dynamics(self, at: float = 0.0, tol: float = ...) -> dict[str, Any]:
        """Keys: system, variant (robot), at, relative_degree, decoupling, eigenvalues and poles
        (lists of ``{re, im}``), stable, unstable, condition_number, block_residual,
        internal_names; the robot also A, T, T_inv (8 x 8) and decoupling_spread."""
    def stable_inverse(
        self,
        trajectory: TrajectorySpec | CompiledTrajectory,
        method: str = "auto",
        options: Mapping[str, Any] | None = None,
        progress: Callable[[int, float, int], Any] | None = None,
    ) -> StableInverse:
        """Runs with the GIL released; ``progress(iteration, change, rhs_evals)`` re-acquires it."""
    def simulate(
        self,
        trajectory: TrajectorySpec | CompiledTrajectory,
        plant: System | None = None,
        solver: Mapping[str, Any] | None = None,
        controller_table: Mapping[str, Any] | None = None,
        simulation: Mapping[str, Any] | None = None,
        controller: str = "stable-inversion",
    ) -> dict[str, Any]:
        """Closed loop of this system (``plant``: another of the same kind, None this one), with
        the ``[solver]``, ``[controller]`` and ``[simulation]`` tables as dicts; the dict of
        :func:`simulate`."""

# -- stable inversion ---------------------------------------------------------------------

def inversion_options(method: str = "auto", options: Mapping[str, Any] | None = None) -> dict[str, Any]: ...
def discrete_options(solver: Mapping[str, Any] | None, dt: float) -> dict[str, Any]: ...
def check_grid(a: float, b: float, dt: float) -> int: ...
def spline_fits() -> int: ...
def sim_integrator(name: str) -> Literal["rk45", "rodas4"]: ...

class StableInverse:
    """Handle on the Rust stable inverse of any continuous plant (not picklable; the facade's
    result is)."""

    @property
    def method(self) -> Method: ...
    @property
    def integrator(self) -> Literal["rk45", "dop853", "none"]: ...
    @property
    def t_start(self) -> float: ...
    @property
    def t_end(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def termination(self) -> Literal["converged", "noise_floor", "iteration_cap"]: ...
    @property
    def converged(self) -> bool: ...
    @property
    def changes(self) -> FloatArray: ...
    @property
    def rhs_evals(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def replay_max_error(self) -> float | None: ...
    @property
    def replay_rhs_evals(self) -> int: ...
    @property
    def note(self) -> str | None: ...
    @property
    def u_max(self) -> float: ...
    @property
    def T(self) -> FloatArray: ...
    @property
    def n_stable(self) -> int: ...
    @property
    def options(self) -> dict[str, Any]: ...
    @property
    def output_window(self) -> tuple[float, float]: ...
    def sample_count(self, dt: float) -> int:
        """Samples every ``dt`` over the output window (OptionError for a bad ``dt``)."""
    def sample(self, dt: float) -> dict[str, FloatArray]:
        """Over the output window: keys t, y_d, dy_d, ddy_d, u_d (n,), x (n, states), w (n, internal)."""
    def evaluate(self, t: FloatArray) -> dict[str, FloatArray]:
        """As :meth:`sample`, at the given times (OptionError outside the window)."""
    def inputs(self, t: FloatArray) -> FloatArray:
        """``u_d`` alone at the given times (any time; OptionError for a NaN time)."""

# -- linear plants ------------------------------------------------------------------------

class LinearSystem:
    """A checked linear SISO plant in normal form (continuous, or discrete with dt)."""

    @property
    def A(self) -> FloatArray: ...
    @property
    def B(self) -> FloatArray: ...
    @property
    def C(self) -> FloatArray: ...
    @property
    def D(self) -> float: ...
    @property
    def dt(self) -> float | None: ...
    @property
    def relative_degree(self) -> int: ...
    @property
    def gain(self) -> float: ...
    def zeros(self) -> npt.NDArray[np.complex128]: ...
    def poles(self) -> npt.NDArray[np.complex128]: ...
    def dc_gain(self) -> float: ...
    def discretize(self, dt: float, method: Literal["zoh"] = "zoh") -> LinearSystem:
        """The discrete plant sampled at ``dt`` through the hold ``method``."""
    @property
    def system(self) -> System:
        """The continuous plant as a :class:`System` (OptionError for a discrete plant)."""

def linear_system(
    a: list[list[float]], b: list[float], c: list[float], d: float = 0.0, dt: float | None = None
) -> LinearSystem: ...
def linear_from_tf(num: list[float], den: list[float], dt: float | None = None) -> LinearSystem: ...
class MimoLinearSystem:
    """A checked square linear plant (m inputs, m outputs) in normal form."""

    @property
    def a(self) -> FloatArray: ...
    @property
    def b(self) -> FloatArray: ...
    @property
    def c(self) -> FloatArray: ...
    @property
    def d(self) -> FloatArray: ...
    @property
    def dt(self) -> float | None: ...
    @property
    def relative_degrees(self) -> list[int]: ...
    @property
    def decoupling(self) -> FloatArray: ...
    def zeros(self) -> npt.NDArray[np.complex128]: ...
    def poles(self) -> npt.NDArray[np.complex128]: ...
    def dc_gain(self) -> FloatArray: ...
    def simulate(
        self,
        trajectories: list[Any],
        solver: dict[str, Any] | None = None,
        controller: dict[str, Any] | None = None,
        simulation: dict[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The closed loop u = u_d + K (x_d - x) (a dict of arrays and metrics per output)."""
    def invert(self, trajectories: list[Any], options: dict[str, Any] | None = None) -> MimoInverse:
        """The exact stable inverse for one trajectory per output (inversion options by name)."""

def mimo_system(
    a: list[list[float]], b: list[list[float]], c: list[list[float]], d: list[list[float]], dt: float | None = None
) -> MimoLinearSystem: ...

class MimoInverse:
    """Handle on a MIMO plant's stable inverse."""

    @property
    def window(self) -> tuple[float, float]: ...
    @property
    def transition(self) -> tuple[float, float]: ...
    def sample(self, dt: float, range: tuple[float, float] | None = None) -> dict[str, FloatArray]:
        """Arrays ``t``, ``u`` (N, m), ``y`` (N, m), ``x`` (N, n), ``eta`` on the round grid."""
    def sample_at(self, t: list[float]) -> dict[str, FloatArray]: ...
    def u_max(self) -> list[float]: ...

class MimoMechanicalSystem:
    """Handle on a compiled mechanical plant with several inputs and outputs."""

    @property
    def spec(self) -> dict[str, Any]: ...
    @property
    def relative_degrees(self) -> list[int]: ...
    @property
    def names(self) -> tuple[list[str], list[str], list[str], list[str]]:
        """States, inputs, outputs, internal states."""
    @property
    def output_matrix(self) -> FloatArray: ...
    @property
    def internal_rows(self) -> FloatArray: ...
    def rhs(self, x: list[float], u: list[float]) -> FloatArray: ...
    def zero_dynamics(self, c: list[float]) -> tuple[FloatArray, FloatArray]: ...
    def simulate(
        self,
        trajectories: list[Any],
        solver: dict[str, Any] | None = None,
        controller: dict[str, Any] | None = None,
        simulation: dict[str, Any] | None = None,
    ) -> dict[str, Any]:
        """The closed loop u = u_d + K (x_d - x) (a dict of arrays and metrics per output)."""
    def invert(self, trajectories: list[Any], options: dict[str, Any] | None = None) -> VectorInverse: ...

def mimo_mechanical_system(spec: dict[str, Any]) -> MimoMechanicalSystem: ...

class VectorInverse:
    """Handle on a nonlinear MIMO plant's stable inverse (collocation)."""

    @property
    def window(self) -> tuple[float, float]: ...
    @property
    def transition(self) -> tuple[float, float]: ...
    @property
    def solver(self) -> tuple[int, int, float]:
        """Newton iterations, pieces, last residual."""
    def sample(self, dt: float, range: tuple[float, float] | None = None) -> dict[str, FloatArray]: ...
    def sample_at(self, t: list[float]) -> dict[str, FloatArray]: ...
    def u_max(self) -> list[float]: ...

class DiscreteInverse:
    """Handle on a discrete plant's inverse sequences."""

    @property
    def range(self) -> tuple[int, int]: ...
    @property
    def computed(self) -> tuple[int, int]: ...
    @property
    def dt(self) -> float: ...
    def samples(self, first: int, last: int) -> dict[str, Any]:
        """Keys k, t, y_d, u_d (n,), x (n, states), w (n, internal)."""
    def inputs_at(self, k: npt.NDArray[np.int64]) -> FloatArray: ...
    def compare(self, first: int, last: int) -> list[dict[str, Any]]:
        """The stable inverse and each baseline through the plant: name, u, y, max_error, rms_error, u_max, diverged_at, note; ptc last, or {name, unavailable}."""
    def ptc(self, first: int, last: int) -> dict[str, Any]:
        """Multirate perfect tracking control through the continuous plant (raises LinearError for a discrete-only or uncontrollable plant)."""

def invert_discrete(
    system: LinearSystem,
    trajectory: TrajectorySpec,
    tail_tol: float = 1e-12,
    hyperbolicity_tol: float = 1e-8,
    max_tail_samples: int = 100000,
) -> DiscreteInverse: ...

# -- mechanical plants from expressions ---------------------------------------------------

class MechanicalSystem:
    """A compiled mechanical plant ``M(q) q'' + f(q, q') = B(q) u``, ``y = c . q``: what only a
    plant given as expressions has (names, relative degree and ``rhs`` are its ``system``'s)."""

    @property
    def dof(self) -> int: ...
    @property
    def output_row(self) -> list[float]: ...
    @property
    def internal_rows(self) -> FloatArray: ...
    @property
    def spec(self) -> dict[str, Any]: ...
    @property
    def system(self) -> System:
        """The compiled plant as a :class:`System` (the same plant, not compiled again)."""

def mechanical_system(spec: Mapping[str, Any]) -> MechanicalSystem:
    """Compile ``{q, dq, mass, forces, input, output, parameters, internal}`` (entries numbers
    or strings of the expression language); ParameterError naming the entry, the expression
    and the position otherwise."""
# -- configuration ------------------------------------------------------------------------

def config_from_toml(text: str) -> dict[str, Any]: ...
def config_from_file(path: str | PathLike[str]) -> dict[str, Any]: ...

# -- closed-loop simulation (stinv::simulate, paper (25)) and reproduction ------------------
def simulate(config: dict[str, Any] | None = None, controller: str = "stable-inversion") -> dict[str, Any]:
    """Closed loop of a configuration dict shaped like the TOML file; arrays ``t, y, y_d, u, x``
    and ``metrics``."""

def compilations() -> int:
    """How many times a mechanical plant was compiled in this process."""

def reproduce(out_dir: str, config: dict[str, Any] | None = None, no_figures: bool = False) -> dict[str, Any]:
    """The paper's reproduction into ``out_dir``; the summary."""

# -- preview (online) inversion -----------------------------------------------------------

def continuous_preview(system: LinearSystem, trajectory: Any, preview: float, t: FloatArray) -> dict[str, Any]: ...
def receding_horizon(
    system: System,
    trajectory: Any,
    preview: float,
    block: float,
    samples_per_block: int,
    method: str,
    options: Mapping[str, Any] | None = None,
    past: Literal["carried", "recomputed"] = "carried",
) -> dict[str, Any]:
    """The receding-horizon preview inverse of any continuous plant: keys t, y_d, u_d, u_exact,
    max_error, inversions."""

class PreviewInverse:
    """The streaming stable inverse of a discrete linear plant with a finite preview."""

    def __init__(self, system: LinearSystem, preview: int) -> None: ...
    @property
    def preview(self) -> int: ...
    @property
    def latency(self) -> int: ...
    @property
    def pushed(self) -> int: ...
    @property
    def kernel(self) -> FloatArray: ...
    def push(self, y: float) -> float | None: ...
    def run(self, y: FloatArray) -> FloatArray: ...
    def reset(self) -> None: ...
    @staticmethod
    def preview_for_tolerance(system: LinearSystem, tol: float) -> int: ...

class MimoPreviewInverse:
    """The streaming stable inverse of a square discrete MIMO plant with a finite preview."""

    def __init__(self, system: MimoLinearSystem, preview: int, hyperbolicity_tol: float | None = None) -> None: ...
    @property
    def preview(self) -> int: ...
    @property
    def latency(self) -> int: ...
    @property
    def pushed(self) -> int: ...
    @property
    def delays(self) -> list[int]: ...
    @property
    def kernel(self) -> FloatArray:
        """The kernel blocks ``(N + 1, m, m)``, flattened row-major as ``m`` rows of ``(N + 1) m``."""
    def push(self, y: FloatArray) -> FloatArray | None:
        """Feed ``y[k]`` (``m`` values); ``u[k - N]`` or ``None`` while the buffer fills."""
    def run(self, y: FloatArray) -> FloatArray:
        """The inputs ``(K, m)`` for a whole reference ``(K, m)``."""
    def reset(self) -> None: ...
    @staticmethod
    def preview_for_tolerance(system: MimoLinearSystem, tol: float) -> int: ...
def sweep_variants(
    plant: Mapping[str, Any], samples: int | None = None, seed: int = 0
) -> tuple[list[str], npt.NDArray[np.float64]]:
    """The variants of ``{name: [values..]}`` (a grid, the first name slowest) or
    ``{name: {"kind": "normal", "mean": .., "sd": ..}}`` (Monte Carlo of ``samples``, seeded):
    the names and an ``(n, len(names))`` array."""

def sweep_run(
    config: dict[str, Any],
    names: list[str],
    values: npt.NDArray[np.float64],
    first: int = 0,
    reinvert: bool = False,
    progress: Callable[[int, int], Any] | None = None,
) -> dict[str, Any]:
    """Run the variants (rows of ``values``, numbered from ``first``) on the configuration, in
    parallel with the GIL released: the columns ``index``, ``names``, ``values`` and the
    metrics."""

def learn_run(
    config: dict[str, Any],
    trials: int = 10,
    tol: float = 0.01,
    feedback: bool = True,
    linearisation: str = "rest",
) -> dict[str, Any]:
    """Learn the feedforward of the configuration on its ``[plant]`` (GIL released), the
    learning filter linearised at ``"rest"`` or along the ``"trajectory"``: per trial
    ``trial``, ``max_abs_error``, ``rms_error``, ``u_max``, ``diverged``; ``best``, ``stop``;
    the best trial's ``t``, ``u``, ``y``, ``yd``."""
