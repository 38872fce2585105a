"""Mechanical plants with several inputs and outputs: ``mass(q) q'' + forces(q, dq) = B(q) u``
with ``B(q)`` of ``n`` rows and ``m`` columns and ``y = C q`` with ``m`` rows, compiled into
Rust and inverted exactly for one reference per output.

``stinv.MechanicalSystem(..., input=[[..], ..], output=[..])`` with an input matrix (one row
per coordinate, one column per input) and a list of outputs makes one. The vector relative
degree is ``(2, .., 2)`` (the decoupling matrix ``C M^-1 B`` must be invertible); the internal
coordinates are the coordinates the outputs do not pick (or ``internal=``), and
:func:`stinv.stable_inverse` solves the zero dynamics' boundary value problem by Chebyshev
collocation and Newton's method, with tails along the linearised manifolds outside the window.

Examples
--------
The PVTOL aircraft (Hauser, Sastry & Meyer 1992) with gravity 1, moving sideways by 1:

>>> import stinv
>>> pvtol = stinv.MechanicalSystem(
...     q=["x", "z", "th"], dq=["dx", "dz", "dth"],
...     mass=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], forces=[0, 1, 0],
...     input=[["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]],
...     output=["x", "z"], parameters={"eps": 0.1})
>>> pvtol.relative_degrees, pvtol.internal_names
((2, 2), ('th', 'dth'))
>>> [round(float(e.real), 4) for e in pvtol.zero_dynamics([0.0, 0.0])]   # +-1/sqrt(eps)
[-3.1623, 3.1623]
>>> x = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0)
>>> z = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)
>>> r = stinv.stable_inverse(pvtol, [x, z], dt=0.01)
>>> r.u_d.shape, r.input_names
((1075, 2), ('u0', 'u1'))
>>> [round(float(v), 9) for v in r.evaluate(30.0).u_d[0]]   # hover: thrust 1, no moment
[1.0, 0.0]
>>> round(float(r.evaluate(0.5).x_d[0, 2]), 4)   # it banks before the move starts
-0.0614
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _core
from .errors import _option_error

__all__ = ["MimoMechanicalSystem"]


def _rows(value: Any, name: str) -> list[list[Any]] | None:
    """``value`` as a list of rows if it is a nested sequence, else ``None``."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        return None
    rows = list(value)
    if rows and all(not isinstance(r, (str, bytes)) and hasattr(r, "__len__") for r in rows):
        return [list(r) for r in rows]
    return None


def is_mimo(input: Any, output: Any) -> bool:  # noqa: A002
    """Whether ``MechanicalSystem``'s ``input`` and ``output`` describe several inputs: an input
    matrix (rows of entries) or a list of outputs."""
    outputs = not isinstance(output, (str, bytes)) and isinstance(output, Sequence)
    return _rows(input, "input") is not None or outputs


class MimoMechanicalSystem:
    """A mechanical plant with ``m`` inputs and ``m`` outputs (see the module docs); made by
    :class:`stinv.MechanicalSystem` when ``input`` is a matrix or ``output`` a list.

    Raises
    ------
    ParameterError
        As :class:`stinv.MechanicalSystem`; also for an input matrix of the wrong width, output
        rows that are linearly dependent, or a singular decoupling matrix ``C M^-1 B`` at the
        equilibrium of ``y = 0`` (its condition number in the message).
    """

    def __init__(
        self,
        q: Sequence[Any],
        dq: Sequence[Any],
        mass: Sequence[Sequence[Any]],
        forces: Sequence[Any],
        input: Any,  # noqa: A002 - the issue's name
        output: Any,
        parameters: Mapping[Any, Any] | None = None,
        internal: Sequence[Any] | None = None,
        inputs: Sequence[str] | None = None,
    ) -> None:
        from .mechanical import _Converter, _parameters

        conv = _Converter(list(q), list(dq))
        rows = _rows(input, "input")
        if rows is None:
            rows = [[v] for v in input]  # a flat list: one input
        outputs = [output] if isinstance(output, (str, bytes)) or not isinstance(output, Sequence) else list(output)
        mass_rows = _rows(mass, "mass")
        if mass_rows is None:
            raise TypeError("mass must be a nested sequence (rows of entries)")
        spec: dict[str, Any] = {
            "q": conv.q_names,
            "dq": conv.dq_names,
            "mass": [[conv.entry(v, f"mass[{i}][{j}]") for j, v in enumerate(row)] for i, row in enumerate(mass_rows)],
            "forces": [conv.entry(v, f"forces[{i}]") for i, v in enumerate(forces)],
            "input": [[conv.entry(v, f"input[{i}][{j}]") for j, v in enumerate(row)] for i, row in enumerate(rows)],
            "output": [conv.entry(v, f"output[{i}]") for i, v in enumerate(outputs)],
            "parameters": _parameters(parameters, conv),
        }
        if internal is not None:
            spec["internal"] = [conv.entry(v, f"internal[{i}]") for i, v in enumerate(internal)]
        if inputs is not None:
            spec["inputs"] = [str(v) for v in inputs]
        self._handle = _core.mimo_mechanical_system(spec)
        self._spec = dict(self._handle.spec)
        names = self._handle.names
        self._names = tuple(tuple(n) for n in names)

    _inverse_options = frozenset({"window", "padding", "tail_tol", "max_padding", "check_dt", "hyperbolicity_tol", "rtol", "max_iterations"})
    _method = "collocation"
    dt = None
    """Continuous time."""

    def __reduce__(self):
        s = self._spec
        return (
            MimoMechanicalSystem,
            (s["q"], s.get("dq", []), s["mass"], s["forces"], s["input"], s["output"], s.get("parameters"), s.get("internal"), s.get("inputs")),
        )

    @property
    def spec(self) -> dict[str, Any]:
        """The specification as compiled (the rates' names filled in)."""
        return dict(self._spec)

    @property
    def q(self) -> tuple[str, ...]:
        """The coordinates' names."""
        return tuple(self._spec["q"])

    @property
    def parameters(self) -> dict[str, float]:
        """The parameter values."""
        return dict(self._spec.get("parameters", {}))

    @property
    def nstates(self) -> int:
        """``2 n``."""
        return len(self._names[0])

    @property
    def ninputs(self) -> int:
        """``m``."""
        return len(self._names[1])

    @property
    def noutputs(self) -> int:
        """``m``."""
        return len(self._names[2])

    @property
    def relative_degrees(self) -> tuple[int, ...]:
        """``(2, .., 2)``."""
        return tuple(self._handle.relative_degrees)

    @property
    def state_names(self) -> tuple[str, ...]:
        """The coordinates, then the rates."""
        return self._names[0]

    @property
    def input_names(self) -> tuple[str, ...]:
        """``u0, u1, ..`` or ``inputs=``."""
        return self._names[1]

    @property
    def output_names(self) -> tuple[str, ...]:
        """The output expressions."""
        return self._names[2]

    @property
    def internal_names(self) -> tuple[str, ...]:
        """The internal coordinates, then their rates."""
        return self._names[3]

    @property
    def output_matrix(self) -> np.ndarray:
        """``C`` of ``y = C q``, ``(m, n)``."""
        return np.asarray(self._handle.output_matrix)

    def rhs(self, x: Sequence[float], u: Sequence[float]) -> np.ndarray:
        """``x' = f(x, u)`` (the plant's own ``M^-1 (B u - f)``)."""
        return np.asarray(self._handle.rhs([float(v) for v in x], [float(v) for v in np.atleast_1d(u)]))

    def zero_dynamics(self, c: Sequence[float]) -> np.ndarray:
        """The eigenvalues of the zero dynamics with the outputs held at ``c``, sorted by real
        part."""
        _, a = self._handle.zero_dynamics([float(v) for v in c])
        a = np.asarray(a)
        if not np.all(np.isfinite(a)):
            from .linear import _param_error

            raise _param_error("c", None, f"the zero dynamics at y = {list(c)} are not finite (the model is not smooth there)")
        eig = np.linalg.eigvals(a) if np.size(a) else np.zeros(0, dtype=complex)
        return np.asarray(sorted(eig, key=lambda e: (e.real, e.imag)), dtype=complex)

    @property
    def _system(self) -> Any:
        """What the SISO-only functions use: refused by name for a MIMO plant."""
        raise _option_error(
            "system",
            None,
            f"a plant with {self.ninputs} inputs and outputs: stinv.stable_inverse takes it (one trajectory per output); "
            "zero_dynamics, simulate, sweep, learn and PreviewInverse take SISO plants only for now (see its zero_dynamics(c))",
        )

    def __repr__(self) -> str:
        return f"MechanicalSystem(q={list(self.q)!r}, output={self._spec['output']!r}, inputs={self.ninputs})"
