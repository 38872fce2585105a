"""Robustness studies: one closed loop on many plant variants, in parallel (Rust, every core),
or on the workers of a Dask cluster.

Each variant is a set of plant parameter overrides (as ``simulate(plant=...)`` takes them): a
full-factorial grid of value lists, or a seeded Monte Carlo draw from :class:`Normal`,
:class:`Uniform` and :class:`LogNormal` distributions. Each is run with the nominal model's
stable inverse, computed once (``reinvert=True``: recomputed from each variant), and gives one
row of metrics, as :func:`stinv.simulate` reports them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from . import _core
from .errors import _option_error
from .simulate import _check_run_arguments
from .system import as_system
from .trajectory import Trajectory
from .trajectory import _resolve as _resolve_trajectory

__all__ = ["Normal", "Uniform", "LogNormal", "SweepResult", "sweep", "METRICS"]

#: The metric columns of a :class:`SweepResult`, in the order of ``stinv sweep``'s CSV.
METRICS: tuple[str, ...] = ("max_abs_error", "rms_error", "final_abs_error", "u_max", "max_internal", "diverged")
#: The columns after the metrics: how each run ended, and a failed run's error.
STATUS: tuple[str, ...] = ("status", "message")


def _real(name: str, value: Any) -> float:
    if isinstance(value, (str, bytes, bool)) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    return float(value)


class _Distribution:
    _kind = ""
    _fields: tuple[str, str] = ("", "")

    def __init__(self, a: float, b: float) -> None:
        self._values = (_real(self._fields[0], a), _real(self._fields[1], b))

    def _spec(self) -> dict[str, Any]:
        return {"kind": self._kind, self._fields[0]: self._values[0], self._fields[1]: self._values[1]}

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self._values == other._values  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((self._kind, self._values))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self._values[0]!r}, {self._values[1]!r})"


class Normal(_Distribution):
    """A normal distribution of a plant parameter, for the Monte Carlo runs of :func:`sweep`.

    Parameters
    ----------
    mean : float
        The mean.
    sd : float
        The standard deviation (``>= 0``; checked by :func:`sweep`).

    Examples
    --------
    >>> import stinv
    >>> stinv.Normal(0.1, 0.005)
    Normal(0.1, 0.005)
    """

    _kind = "normal"
    _fields = ("mean", "sd")

    def __init__(self, mean: float, sd: float) -> None:
        super().__init__(mean, sd)

    @property
    def mean(self) -> float:
        """The mean."""
        return self._values[0]

    @property
    def sd(self) -> float:
        """The standard deviation."""
        return self._values[1]


class Uniform(_Distribution):
    """A uniform distribution on ``[lo, hi)`` of a plant parameter (see :func:`sweep`).

    Parameters
    ----------
    lo, hi : float
        The ends (``lo <= hi``; checked by :func:`sweep`).

    Examples
    --------
    >>> import stinv
    >>> stinv.Uniform(0.48, 0.52).hi
    0.52
    """

    _kind = "uniform"
    _fields = ("lo", "hi")

    def __init__(self, lo: float, hi: float) -> None:
        super().__init__(lo, hi)

    @property
    def lo(self) -> float:
        """The lower end."""
        return self._values[0]

    @property
    def hi(self) -> float:
        """The upper end."""
        return self._values[1]


class LogNormal(_Distribution):
    """``exp(N(mu, sigma))``: a positive plant parameter with median ``exp(mu)`` (see
    :func:`sweep`).

    Parameters
    ----------
    mu : float
        The mean of the logarithm.
    sigma : float
        The standard deviation of the logarithm (``>= 0``).

    Examples
    --------
    >>> import math, stinv
    >>> stinv.LogNormal(math.log(0.5), 0.02).sigma
    0.02
    """

    _kind = "lognormal"
    _fields = ("mu", "sigma")

    def __init__(self, mu: float, sigma: float) -> None:
        super().__init__(mu, sigma)

    @property
    def mu(self) -> float:
        """The mean of the logarithm."""
        return self._values[0]

    @property
    def sigma(self) -> float:
        """The standard deviation of the logarithm."""
        return self._values[1]


class SweepResult:
    """The rows of :func:`sweep`, one per variant in variant order, as numpy columns.

    Attributes
    ----------
    names : tuple of str
        The parameters varied.
    index : numpy.ndarray
        The variants' indices, ``(n,)`` integers.
    values : numpy.ndarray
        The parameter values, ``(n, len(names))``; ``result[name]`` is one column.
    max_abs_error, rms_error, final_abs_error, u_max, max_internal : numpy.ndarray
        The metrics of each variant's closed loop, as :class:`stinv.Simulation` has them.
    diverged : numpy.ndarray
        Whether each run diverged (booleans).
    status : numpy.ndarray
        How each run ended (strings): ``"ok"``, ``"diverged"``, or ``"failed"`` for a variant
        that could not be run (a value the plant refuses, a run or re-inversion that fails).
        A failed variant does not stop the sweep: its metrics are NaN (``diverged`` False).
    message : numpy.ndarray
        A failed variant's error, naming its index and values (objects, ``""`` for the
        others).
    monte_carlo : bool
        Whether the variants were drawn from distributions (else a grid).
    reinvert : bool
        Whether the inverse was recomputed for each variant.
    """

    def __init__(self, raw: Mapping[str, Any], monte_carlo: bool, reinvert: bool) -> None:
        self.names: tuple[str, ...] = tuple(raw["names"])
        self.index: np.ndarray = np.asarray(raw["index"])
        self.values: np.ndarray = np.asarray(raw["values"], dtype=float).reshape(len(self.index), len(self.names))
        self.max_abs_error: np.ndarray = np.asarray(raw["max_abs_error"])
        self.rms_error: np.ndarray = np.asarray(raw["rms_error"])
        self.final_abs_error: np.ndarray = np.asarray(raw["final_abs_error"])
        self.u_max: np.ndarray = np.asarray(raw["u_max"])
        self.max_internal: np.ndarray = np.asarray(raw["max_internal"])
        self.diverged: np.ndarray = np.asarray(raw["diverged"], dtype=bool)
        self.status: np.ndarray = np.asarray(list(raw["status"]), dtype=str).reshape(len(self.index))
        self.message: np.ndarray = np.asarray(list(raw["message"]), dtype=object).reshape(len(self.index))
        self.monte_carlo = monte_carlo
        self.reinvert = reinvert

    def __len__(self) -> int:
        return len(self.index)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.names:
            return self.values[:, self.names.index(name)]
        if name in METRICS or name in STATUS:
            return getattr(self, name)
        raise KeyError(
            f"{name!r} is neither a parameter ({', '.join(self.names)}) nor a column ({', '.join(METRICS + STATUS)})"
        )

    def to_pandas(self) -> Any:
        """The rows as a :class:`pandas.DataFrame` (columns: ``index``, the parameters, the
        metrics, ``status``, ``message``; the same as ``stinv sweep``'s CSV). Needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError(
                "SweepResult.to_pandas needs pandas, which is not installed: pip install stinv[pandas] (or pip install pandas)"
            ) from e
        data: dict[str, Any] = {"index": self.index}
        for j, name in enumerate(self.names):
            data[name] = self.values[:, j]
        for name in METRICS + STATUS:
            data[name] = getattr(self, name)
        return pd.DataFrame(data)

    def __repr__(self) -> str:
        kind = "Monte Carlo" if self.monte_carlo else "grid"
        ran = self.status != "failed"
        worst = f" worst max_abs_error={np.max(self.max_abs_error[ran]):.3e}" if np.any(ran) else ""
        failed = f" ({np.count_nonzero(~ran)} failed)" if not np.all(ran) else ""
        return f"<SweepResult {kind} of {len(self)} variants over {', '.join(self.names)}{worst}{failed}>"


def _specs(plant: Any) -> tuple[dict[str, Any], bool]:
    """The variant specification the core reads, and whether it is a Monte Carlo one."""
    if not isinstance(plant, Mapping) or not plant:
        raise _option_error("plant", plant, "plant must be a non-empty mapping {name: [values..] or a distribution}")
    specs: dict[str, Any] = {}
    monte_carlo = False
    for name, spec in plant.items():
        if not isinstance(name, str):
            raise TypeError(f"plant: parameter names must be str, got {name!r}")
        if isinstance(spec, _Distribution):
            specs[name] = spec._spec()
            monte_carlo = True
        elif isinstance(spec, (str, bytes)):
            raise TypeError(f"plant[{name!r}] must be a sequence of numbers or a distribution, got {spec!r}")
        elif isinstance(spec, (Sequence, np.ndarray)):
            specs[name] = [_real(f"plant[{name!r}]", v) for v in np.asarray(spec, dtype=object).ravel()]
        else:
            specs[name] = [_real(f"plant[{name!r}]", spec)]
    return specs, monte_carlo


def _config(system: Any, trajectory: Trajectory, controller: str | None, options: Mapping[str, Any]) -> dict[str, Any]:
    """The configuration (a dict shaped like the TOML file) of the nominal system."""
    opts = dict(options)
    method = opts.pop("method", None)
    solver = dict(opts.pop("solver_options", None) or {})
    if method is not None:
        solver["method"] = method
    control: dict[str, Any] = {} if controller is None else {"kind": controller}
    for name in ("ap", "ad"):
        if opts.get(name) is not None:
            control[name] = float(opts.pop(name))
        opts.pop(name, None)
    gains = opts.pop("gains", None)
    if gains is not None:
        control["gains"] = [float(g) for g in gains]
    sim_names = ("t_start", "t_end", "rtol", "atol", "dt", "integrator")
    _check_run_arguments(*(opts.get(n) for n in ("t_start", "t_end", "rtol", "atol", "dt")))
    sim = {n: opts.pop(n) for n in sim_names if opts.get(n) is not None}
    for n in sim_names:
        opts.pop(n, None)
    if opts:
        name = sorted(opts)[0]
        raise TypeError(f"sweep() got an unexpected keyword argument {name!r}")
    # The system's own [system] table: what every worker (a Dask task too) builds its variants
    # from.
    return {
        "system": system._config_section(),
        "trajectory": trajectory._spec(),
        "solver": solver,
        "controller": control,
        "simulation": sim,
    }


def _run_chunk(cfg: dict[str, Any], names: list[str], values: np.ndarray, first: int, reinvert: bool) -> dict[str, Any]:
    """One chunk of variants (a Dask task): the columns of ``_core.sweep_run``."""
    return dict(_core.sweep_run(cfg, names, values, first, reinvert))


def _concatenate(parts: Sequence[Mapping[str, Any]], names: list[str]) -> dict[str, Any]:
    out: dict[str, Any] = {"names": names}
    for key in ("index", "max_abs_error", "rms_error", "final_abs_error", "u_max", "max_internal", "diverged"):
        out[key] = np.concatenate([np.asarray(p[key]) for p in parts])
    for key in STATUS:
        out[key] = [text for p in parts for text in p[key]]
    out["values"] = np.concatenate([np.asarray(p["values"]).reshape(-1, len(names)) for p in parts])
    return out


def sweep(
    system: Any = None,
    trajectory: Trajectory | None = None,
    plant: Mapping[str, Any] | None = None,
    *,
    samples: int | None = None,
    seed: int = 0,
    reinvert: bool = False,
    controller: str | None = None,
    client: Any = None,
    chunk_size: int | None = None,
    progress: Callable[[int, int], Any] | None = None,
    **options: Any,
) -> SweepResult:
    """Run the closed loop of ``system`` on every plant variant of ``plant``, in parallel.

    The variants run in Rust on every core (the GIL released), or, with ``client``, in chunks
    on the workers of a Dask cluster; either way the rows are the same, bit for bit, and a
    seeded Monte Carlo run gives the same rows whatever the thread count or chunking.

    Parameters
    ----------
    system : optional
        The nominal model, as :func:`stinv.as_system` takes it (the paper's robot by default):
        a :class:`Robot`, a :class:`MechanicalSystem`, a single-input :class:`LinearSystem`
        (continuous or discrete: a discrete one runs sample by sample, as :func:`stinv.simulate`
        runs it) or a ``[system]`` table such as ``{"kind": "cart-pole"}``. A linear plant's
        parameters are its coefficients: ``A[i][j]``, ``B[i]``, ``C[i]``, ``D`` (``num[i]``,
        ``den[i]`` for a ``{"kind": "linear", "num": .., "den": ..}`` table) and ``gain``, a
        factor on the output (the variant ``gain = k`` is the plant ``k G``). A MIMO plant is
        refused (no closed loop takes one).
    trajectory : Trajectory, optional
        The desired output (the paper's by default).
    plant : mapping
        ``{name: [values..]}`` for the full-factorial grid (the first name varies slowest), or
        ``{name: Normal(..) | Uniform(..) | LogNormal(..)}`` for a Monte Carlo draw of
        ``samples`` variants.
    samples : int, optional
        The Monte Carlo sample count.
    seed : int, optional
        The Monte Carlo seed (variant ``k``'s values depend on the seed and ``k`` only).
    reinvert : bool, optional
        Recompute the inverse from each variant (model = plant) instead of feeding every
        variant the nominal inverse: what is left is the feedback's error alone.
    controller : str, optional
        As :func:`stinv.simulate` (default: stable inversion).
    client : dask.distributed.Client, optional
        Run the variants (drawn once, here) as chunks on the cluster's workers.
    chunk_size : int, optional
        Variants per Dask task (default: about four tasks per worker).
    progress : callable, optional
        ``progress(done, total)``, called now and then during a local run.
    **options
        ``method``, ``solver_options``, ``gains``, ``ap``, ``ad``, ``t_start``, ``t_end``,
        ``rtol``, ``atol``, ``dt``, ``integrator``: as :func:`stinv.simulate`.

    Returns
    -------
    SweepResult

    Raises
    ------
    OptionError
        For a bad specification (an empty list, ``sd < 0``, ``lo > hi``, no samples, too many
        variants), named in the message, before any run.
    ParameterError
        For a parameter the plant does not have, before any run. A value the plant refuses
        does not raise: that variant's row has ``status == "failed"``, NaN metrics and the
        error as its ``message``; the other rows are unchanged.

    Examples
    --------
    >>> import stinv
    >>> r = stinv.sweep({"kind": "cart-pole"}, stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5),
    ...                 plant={"m_p": [0.09, 0.1, 0.11]})
    >>> bool(r.max_abs_error[1] < min(r.max_abs_error[0], r.max_abs_error[2]))
    True
    """
    sys = as_system(system, "system")
    traj = _resolve_trajectory(trajectory)
    specs, monte_carlo = _specs(plant)
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 0):
        raise _option_error("samples", samples, f"samples = {samples!r} must be a whole number >= 0")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < 2**64:
        raise _option_error("seed", seed, f"seed = {seed!r} must be a whole number in [0, 2**64)")
    if progress is not None and not callable(progress):
        raise TypeError("progress must be callable or None")
    cfg = _config(sys, traj, controller, options)
    names, values = _core.sweep_variants(specs, None if samples is None else int(samples), int(seed))
    values = np.ascontiguousarray(values)
    if client is None:
        raw = _core.sweep_run(cfg, names, values, 0, bool(reinvert), progress)
        return SweepResult(raw, monte_carlo, bool(reinvert))
    n = len(values)
    if chunk_size is None:
        workers = max(1, len(getattr(client, "scheduler_info", lambda: {})().get("workers", {})) or 1)
        chunk_size = max(1, math.ceil(n / (4 * workers)))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise _option_error("chunk_size", chunk_size, f"chunk_size = {chunk_size!r} must be a whole number >= 1")
    futures = [
        client.submit(_run_chunk, cfg, list(names), values[a : a + chunk_size], a, bool(reinvert), pure=False)
        for a in range(0, n, int(chunk_size))
    ]
    parts = client.gather(futures)
    return SweepResult(_concatenate(parts, list(names)), monte_carlo, bool(reinvert))
