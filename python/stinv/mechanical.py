"""Mechanical plants from expressions: ``M(q) q'' + f(q, q') = B(q) u``, ``y = c . q``.

The entries are numbers, strings of the expression language, or sympy expressions (printed to
that language). Rust compiles them once into tapes; every evaluation of the inversion, the
Jacobians (by dual numbers) and the closed loop runs in Rust, with no call back into Python.

The language: numbers, names of coordinates, rates and parameters, ``pi``, ``+ - * /``,
powers ``^`` or ``**``, parentheses, and ``sin cos tan exp log sqrt sinh cosh tanh asin acos
atan atan2 abs sign`` (sympy's ``Abs`` and ``ln`` too).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from .errors import ConfigError, ParameterError
from ._eigen import EigenSplit
from ._held import HeldSystem

__all__ = ["MechanicalSystem", "SystemZeroDynamics"]


def _is_sympy(obj: Any) -> bool:
    # Applied undefined functions (dynamicsymbols) are classes made at run time, without a
    # module of their own: look along the MRO.
    return any((getattr(c, "__module__", None) or "").startswith("sympy") for c in type(obj).__mro__)


def _param_error(name: str, message: str) -> ParameterError:
    e = ParameterError(message)
    e.name = name
    return e


def _clean(name: str) -> str:
    """A sympy name as the expression language spells names: LaTeX-ish decorations
    (``m_{c}``, ``theta'``) become underscores (``m_c``, ``theta_``)."""
    out = "".join(c if (c.isalnum() or c == "_") else "_" for c in name.replace("{", "").replace("}", ""))
    if not out or out[0].isdigit():
        out = "_" + out
    return out


def _printer() -> Any:
    """A sympy printer whose output the expression language reads exactly."""
    from sympy.printing.str import StrPrinter

    class _Printer(StrPrinter):  # type: ignore[misc]
        def _print_Symbol(self, expr: Any) -> str:
            return _clean(expr.name)

        def _print_sec(self, expr: Any) -> str:
            return f"(1/cos({self._print(expr.args[0])}))"

        def _print_csc(self, expr: Any) -> str:
            return f"(1/sin({self._print(expr.args[0])}))"

        def _print_cot(self, expr: Any) -> str:
            return f"(1/tan({self._print(expr.args[0])}))"

        def _print_Float(self, expr: Any) -> str:
            return repr(float(expr))

        def _print_Rational(self, expr: Any) -> str:
            return f"({expr.p}/{expr.q})"

        def _print_Exp1(self, expr: Any) -> str:
            return "exp(1)"

        def _print_Pi(self, expr: Any) -> str:
            # sympy.pi as its value: the name pi would be a parameter or coordinate of that name.
            return repr(float(expr))

        def _print_ImaginaryUnit(self, expr: Any) -> str:
            raise _param_error("I", "a mechanical plant's expressions must be real (found the imaginary unit I)")

        def _print_Derivative(self, expr: Any) -> str:
            raise _param_error(
                str(expr),
                f"the derivative {expr} is neither a coordinate nor a rate (accelerations belong in mass, "
                "higher derivatives are not supported)",
            )

    return _Printer({"full_prec": True})


def _dynamic_name(obj: Any, what: str) -> str:
    """The name of a coordinate or rate: a str, a sympy Symbol, or a dynamicsymbol ``x(t)``."""
    if isinstance(obj, str):
        return obj
    if _is_sympy(obj):
        import sympy

        if isinstance(obj, sympy.Symbol):
            return _clean(obj.name)
        if isinstance(obj, sympy.Derivative) and len(obj.variables) == 1:
            return "d" + _dynamic_name(obj.expr, what)
        if isinstance(obj, sympy.core.function.AppliedUndef):
            return _clean(obj.func.__name__)
    raise TypeError(f"{what} entries must be names (str) or sympy symbols, got {obj!r}")


class _Converter:
    """Entries (numbers, strings, sympy expressions) to what the core reads."""

    def __init__(self, q: Sequence[Any], dq: Sequence[Any]) -> None:
        self.q_names = [_dynamic_name(v, "q") for v in q]
        self.dq_names = [_dynamic_name(v, "dq") for v in dq]
        self.rates: dict[Any, Any] = {}
        self.coords: dict[Any, Any] = {}
        self._print: Any = None
        # The sympy name behind each printed name: two symbols printing alike would be merged.
        self._names: dict[str, str] = {}
        for v in list(q) + list(dq):
            if _is_sympy(v):
                self.register(v)
        sym = [v for v in list(q) + list(dq) if _is_sympy(v)]
        if sym:
            import sympy

            for v, name in zip(dq, self.dq_names):
                if _is_sympy(v) and not isinstance(v, sympy.Symbol):
                    self.rates[v] = sympy.Symbol(name)
            for v, name in zip(q, self.q_names):
                if _is_sympy(v) and not isinstance(v, sympy.Symbol):
                    self.coords[v] = sympy.Symbol(name)

    def register(self, obj: Any, field: str | None = None) -> None:
        """Note the sympy symbol (or dynamicsymbol, or derivative of one) ``obj`` under its
        printed name; a :class:`ParameterError` naming both if another prints alike."""
        import sympy

        if isinstance(obj, sympy.Derivative):
            return
        raw = obj.func.__name__ if isinstance(obj, sympy.core.function.AppliedUndef) else getattr(obj, "name", None)
        if not isinstance(raw, str):
            return
        name = _clean(raw)
        other = self._names.setdefault(name, raw)
        if other != raw:
            where = f" (in {field})" if field else ""
            raise _param_error(
                name,
                f"the sympy symbols {other!r} and {raw!r}{where} both print as {name!r} and would be "
                "merged into one name; rename one of them",
            )

    @staticmethod
    def _finite(value: float, field: str) -> float:
        if not np.isfinite(value):
            e = _param_error(field, f"{field} = {value} is not finite")
            e.value = value
            raise e
        return value

    def entry(self, value: Any, field: str) -> Any:
        if isinstance(value, bool):
            raise TypeError(f"{field}: expected a number, a string or a sympy expression, got {value!r}")
        if isinstance(value, (int, float, np.integer, np.floating)):
            return self._finite(float(value), field)
        if isinstance(value, str):
            return value
        if _is_sympy(value):
            import sympy

            expr = sympy.sympify(value)
            for sym in sorted(expr.free_symbols, key=str):
                self.register(sym, field)
            for fn in sorted(expr.atoms(sympy.core.function.AppliedUndef), key=str):
                self.register(fn, field)
            if self.rates:
                expr = expr.xreplace(self.rates)
            if self.coords:
                expr = expr.xreplace(self.coords)
            if expr.is_Number or expr in (sympy.oo, -sympy.oo, sympy.zoo, sympy.nan):
                try:
                    return self._finite(float(expr), field)
                except (TypeError, OverflowError):
                    raise _param_error(field, f"{field} = {expr} is not a finite number") from None
            if self._print is None:
                self._print = _printer()
            try:
                return self._print.doprint(expr)
            except ParameterError as e:
                raise _param_error(field, f"{field}: {e}") from None
        raise TypeError(
            f"{field}: expected a number, a string or a sympy expression, got {type(value).__name__} {value!r}"
        )


def _parameters(parameters: Mapping[Any, Any] | None, conv: _Converter | None = None) -> dict[str, float]:
    out: dict[str, float] = {}
    given: dict[str, Any] = {}
    for k, v in dict(parameters or {}).items():
        name = k if isinstance(k, str) else getattr(k, "name", None)
        if _is_sympy(k) and isinstance(name, str):
            if conv is not None:
                conv.register(k, "parameters")
            name = _clean(name)
        if isinstance(name, str) and name in given:
            raise _param_error(
                name, f"the parameters {given[name]!r} and {k!r} both print as {name!r}; rename one of them"
            )
        if isinstance(name, str):
            given[name] = k
        if not isinstance(name, str):
            raise TypeError(f"parameter names must be str or sympy symbols, got {k!r}")
        if isinstance(v, (str, bytes, bool)):
            raise TypeError(f"parameter {name} must be a real number, got {v!r}")
        value = float(v)
        if not np.isfinite(value):
            e = _param_error(name, f"parameter {name} = {value} is not finite")
            e.value = value
            raise e
        out[name] = value
    return out


class MechanicalSystem(HeldSystem):
    """A mechanical plant ``mass(q) q'' + forces(q, dq) = input(q) u`` with output
    ``y = output(q)``, compiled into Rust (see the module docs for the expression language).

    Parameters
    ----------
    q, dq : sequence of str or sympy symbols
        The coordinates and their rates (names, sympy ``Symbol`` s, or
        ``sympy.physics.mechanics.dynamicsymbols`` ``x(t)`` and their derivatives).
    mass : nested sequence
        The ``n x n`` mass matrix, entries in ``q`` (numbers, strings or sympy expressions).
    forces : sequence
        The ``n`` forces ``f(q, dq)``: everything but the inertia term (Coriolis and
        centrifugal terms, springs, friction, gravity), with ``M q'' + f = B u``.
    input : sequence
        The input direction ``B(q)``, ``n`` entries; or the input matrix, one row of ``m``
        entries per coordinate, for a plant with ``m`` inputs (then ``output`` lists ``m``
        outputs and the result is a :class:`stinv.mimo_mechanical.MimoMechanicalSystem`).
    output : number, str or sympy expression, or a list of them
        The output, **linear** in ``q`` (``y = c . q`` with a constant row ``c``, no offset);
        anything else is a :class:`ParameterError` saying where it is not linear.
    parameters : mapping, optional
        Values of the other names (str or sympy symbols), folded in as constants.
    internal : sequence, optional
        ``n - 1`` expressions linear in ``q``: the internal coordinates ``eta`` (default: chosen
        from the rest configurations so that ``eta`` stays put while ``y`` moves). They change
        the coordinates of :attr:`StableInverse.w`, not ``u_d`` or the desired state.

    Raises
    ------
    ParameterError
        A parse error (naming the entry, the expression and the position: attributes ``name``,
        ``expression``, ``position``), an unknown symbol (``symbol``), sizes that do not fit,
        an output that is not linear in ``q``, a mass matrix singular at the equilibrium of
        ``y = 0``, or an input that does not reach ``y''`` (no relative degree 2).

    Examples
    --------
    The cart-pole (cart position ``x``, rod angle ``theta`` from upright):

    >>> import stinv
    >>> cp = stinv.MechanicalSystem(
    ...     q=["x", "theta"], dq=["dx", "dtheta"],
    ...     mass=[["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l**2"]],
    ...     forces=["-m_p*l*sin(theta)*dtheta**2", "-m_p*g*l*sin(theta)"],
    ...     input=[1, 0], output="x",
    ...     parameters={"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81})
    >>> cp.state_names
    ('x', 'theta', 'dx', 'dtheta')
    >>> zd = stinv.zero_dynamics(cp)            # theta'' = (g/l) sin(theta): +-sqrt(g/l)
    >>> [round(float(z.real), 4) for z in zd.eigenvalues]
    [-4.4294, 4.4294]
    >>> r = stinv.stable_inverse(cp, stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5), dt=0.01)
    >>> r.converged, r.x.shape[1], round(r.u_max, 3)
    (True, 4, 1.759)
    """

    def __new__(cls, q: Any = None, dq: Any = None, mass: Any = None, forces: Any = None, input: Any = None, output: Any = None, parameters: Any = None, internal: Any = None, **kwargs: Any) -> Any:  # noqa: A002
        # An input matrix or a list of outputs: several inputs (stinv.mimo_mechanical).
        from .mimo_mechanical import MimoMechanicalSystem, is_mimo

        if cls is MechanicalSystem and input is not None and is_mimo(input, output):
            return MimoMechanicalSystem(q, dq, mass, forces, input, output, parameters, internal, **kwargs)
        return super().__new__(cls)

    def __init__(
        self,
        q: Sequence[Any],
        dq: Sequence[Any],
        mass: Sequence[Sequence[Any]],
        forces: Sequence[Any],
        input: Sequence[Any],  # noqa: A002 - the issue's name
        output: Any,
        parameters: Mapping[Any, Any] | None = None,
        internal: Sequence[Any] | None = None,
    ) -> None:
        for name, v in (("q", q), ("dq", dq), ("forces", forces), ("input", input), ("mass", mass)):
            if isinstance(v, (str, bytes)) or not hasattr(v, "__len__"):
                raise TypeError(f"{name} must be a sequence, got {v!r}")
        conv = _Converter(list(q), list(dq))
        mass_rows = [list(row) if not isinstance(row, (str, bytes)) and hasattr(row, "__len__") else None for row in mass]
        if any(r is None for r in mass_rows):
            raise TypeError("mass must be a nested sequence (rows of entries)")
        spec: dict[str, Any] = {
            "q": conv.q_names,
            "dq": conv.dq_names,
            "mass": [[conv.entry(v, f"mass[{i}][{j}]") for j, v in enumerate(row)] for i, row in enumerate(mass_rows)],
            "forces": [conv.entry(v, f"forces[{i}]") for i, v in enumerate(forces)],
            "input": [conv.entry(v, f"input[{i}]") for i, v in enumerate(input)],
            "output": conv.entry(output, "output"),
            "parameters": _parameters(parameters, conv),
        }
        if internal is not None:
            spec["internal"] = [conv.entry(v, f"internal[{i}]") for i, v in enumerate(internal)]
        self._handle = _core.mechanical_system(spec)
        self._spec = dict(self._handle.spec)

    @classmethod
    def from_sympy(
        cls,
        method: Any,
        input: Any,  # noqa: A002
        output: Any,
        parameters: Mapping[Any, Any] | None = None,
        internal: Sequence[Any] | None = None,
    ) -> MechanicalSystem:
        """The plant of a ``sympy.physics.mechanics`` ``LagrangesMethod`` or ``KanesMethod``.

        The equations are read from ``method.mass_matrix`` and ``method.forcing``
        (``M q'' = F``; formed first if needed); ``input`` is the symbol (or dynamicsymbol) of
        the scalar input, in which ``F`` must be affine: ``B = dF/du``, ``f = -F|_{u=0}``. For
        Kane's method the speeds must be the coordinates' rates (``u_i = q_i'``).

        Parameters
        ----------
        method : LagrangesMethod or KanesMethod
        input : sympy symbol, or a sequence of them
            Several inputs make a :class:`MimoMechanicalSystem` with ``B = dF/du`` of one
            column per input.
        output : sympy expression or str, or a sequence of them (one per input)
            Linear in the coordinates.
        parameters : mapping, optional
            Values of the remaining symbols.
        internal : sequence, optional
            As :class:`MechanicalSystem`.

        Raises
        ------
        ParameterError
            If ``F`` is not affine in ``input``, Kane's speeds are not the rates, or as
            :class:`MechanicalSystem`.
        """
        import sympy
        from sympy.physics.mechanics import dynamicsymbols

        t = dynamicsymbols._t
        q = list(method.q)
        if hasattr(method, "kindiffdict"):  # KanesMethod
            if getattr(method, "_fr", None) is None:
                method.kanes_equations(method.bodies, method.loads)
            kd = method.kindiffdict()
            speeds = list(method.u)
            if len(speeds) != len(q):
                raise _param_error("u", f"Kane's method has {len(speeds)} speeds for {len(q)} coordinates")
            for qi, ui in zip(q, speeds):
                if sympy.simplify(kd.get(qi.diff(t), qi.diff(t)) - ui) != 0:
                    raise _param_error(
                        str(ui),
                        f"the speed {ui} is not the rate of {qi} ({qi.diff(t)} = {kd.get(qi.diff(t))}); "
                        "choose the kinematic equations u_i = q_i'",
                    )
            rates = {ui: qi.diff(t) for qi, ui in zip(q, speeds)}
            rates.update({ui.diff(t): qi.diff(t, 2) for qi, ui in zip(q, speeds)})
            mass = method.mass_matrix.xreplace(rates)
            forcing = method.forcing.xreplace(rates)
        else:  # LagrangesMethod
            try:
                mass, forcing = method.mass_matrix, method.forcing
            except (AttributeError, ValueError, TypeError):
                method.form_lagranges_equations()
                mass, forcing = method.mass_matrix, method.forcing
        forcing = sympy.Matrix(forcing)
        dq = [qi.diff(t) for qi in q]
        n = len(q)
        if isinstance(input, (str, bytes)) or not hasattr(input, "__len__"):
            b = forcing.diff(input)
            if any(sympy.simplify(e) != 0 for e in b.diff(input)):
                raise _param_error(str(input), f"the forcing is not affine in the input {input}")
            f = -forcing.xreplace({input: 0})
            entries: Any = [b[i] for i in range(n)]
        else:
            # Several inputs: B = dF/du, n x m, one column per input.
            inputs = list(input)
            b = forcing.jacobian(inputs)
            for j, u in enumerate(inputs):
                if any(sympy.simplify(e) != 0 for e in b[:, j].jacobian(inputs)):
                    raise _param_error(str(u), f"the forcing is not affine in the input {u}")
            f = -forcing.xreplace({u: 0 for u in inputs})
            entries = [[b[i, j] for j in range(len(inputs))] for i in range(n)]
            if isinstance(output, (str, bytes)) or not hasattr(output, "__len__"):
                output = [output]
            output = list(output)
        return cls(
            q=q,
            dq=dq,
            mass=[[mass[i, j] for j in range(n)] for i in range(n)],
            forces=[f[i] for i in range(n)],
            input=entries,
            output=output,
            parameters=parameters,
            internal=internal,
        )

    # -- properties -------------------------------------------------------------------------

    @property
    def q(self) -> tuple[str, ...]:
        """The coordinates' names."""
        return tuple(self._spec["q"])

    @property
    def dq(self) -> tuple[str, ...]:
        """The rates' names."""
        return tuple(self._spec["dq"])

    @property
    def dof(self) -> int:
        """The number of coordinates ``n``."""
        return int(self._handle.dof)

    @property
    def state_names(self) -> tuple[str, ...]:
        """The plant states ``(q, dq)``: the columns of ``x`` in results."""
        return tuple(self._system.state_names)

    @property
    def nstates(self) -> int:
        """The number of states ``2 n`` (python-control's name)."""
        return 2 * self.dof

    @property
    def internal_names(self) -> tuple[str, ...]:
        """The internal states ``(eta, eta')``: the columns of ``w`` in results."""
        return tuple(self._system.internal_names)

    @property
    def output_row(self) -> np.ndarray:
        """``c`` of ``y = c . q``."""
        return np.asarray(self._handle.output_row)

    @property
    def internal_rows(self) -> np.ndarray:
        """``N`` of ``eta = N q``, ``(n - 1, n)``."""
        return np.asarray(self._handle.internal_rows)

    @property
    def parameters(self) -> dict[str, float]:
        """The parameter values."""
        return dict(self._spec.get("parameters", {}))

    @property
    def relative_degree(self) -> int:
        """The output's relative degree (2)."""
        return int(self._system.relative_degree)

    @property
    def spec(self) -> dict[str, Any]:
        """The plant as the core reads it: the fields of ``[system] kind = "mechanical"``."""
        return dict(self._spec)

    def rhs(self, x: Sequence[float], u: float) -> np.ndarray:
        """The plant's right-hand side ``x' = (dq, M^{-1} (B u - f))`` at one state (evaluated
        in Rust; for checks)."""
        return np.asarray(self._system.rhs([float(v) for v in x], float(u)))

    def to_toml(self) -> str:
        """The ``[system]`` table of a TOML configuration for ``stinv`` on the command line."""

        def value(v: Any) -> str:
            if isinstance(v, str):
                return _toml_string(v)
            if isinstance(v, (list, tuple)):
                return "[" + ", ".join(value(x) for x in v) + "]"
            return repr(float(v))

        lines = ["[system]", 'kind = "mechanical"']
        for key in ("q", "dq", "mass", "forces", "input", "output", "internal"):
            if key in self._spec:
                lines.append(f"{key} = {value(self._spec[key])}")
        params = self._spec.get("parameters", {})
        if params:

            def key(k: str) -> str:
                # TOML bare keys are ASCII letters, digits, _ and -; anything else is quoted.
                return k if k and all(c.isascii() and (c.isalnum() or c in "_-") for c in k) else value(k)

            lines.append("parameters = { " + ", ".join(f"{key(k)} = {float(v)!r}" for k, v in params.items()) + " }")
        return "\n".join(lines) + "\n"

    def _build_system(self) -> Any:
        """The compiled plant as a ``stinv._core.System`` (the same plant: never compiled
        again)."""
        return self._handle.system

    def _config_section(self) -> dict[str, Any]:
        """The ``[system]`` table of this plant."""
        return {"kind": "mechanical", **self._spec}

    def _mismatch(self, plant: Any) -> Any:
        """The simulated plant of a model mismatch: this plant with the parameter overrides of
        ``plant`` (a mapping), compiled once."""
        if not isinstance(plant, Mapping):
            raise TypeError("plant must be a mapping of parameter overrides for a mechanical system")
        return self._with_parameters(plant)._system

    def _with_parameters(self, overrides: Mapping[Any, Any]) -> MechanicalSystem:
        """The same plant with some parameter values changed (each must name a parameter)."""
        params = dict(self.parameters)
        for k, v in overrides.items():
            name = str(k)
            if name not in params:
                known = ", ".join(sorted(params)) or "none"
                raise ConfigError(f"invalid [plant]: '{name}' is not a parameter of the model (its parameters: {known})")
            params[name] = float(v)
        return _from_spec({**self._spec, "parameters": params})

    def __reduce__(self):
        return (_from_spec, (self._spec,))

    def __repr__(self) -> str:
        return f"MechanicalSystem(q={list(self.q)!r}, output={self._spec['output']!r}, parameters={len(self.parameters)})"


def _toml_string(text: str) -> str:
    """A TOML basic string: backslash, quote and every control character escaped (a newline or
    carriage return in an expression wrote TOML that did not parse)."""
    out = []
    for c in text:
        if c == "\\":
            out.append("\\\\")
        elif c == '"':
            out.append('\\"')
        elif c == "\n":
            out.append("\\n")
        elif c == "\r":
            out.append("\\r")
        elif c == "\t":
            out.append("\\t")
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04X}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _from_spec(spec: Mapping[str, Any]) -> MechanicalSystem:
    return MechanicalSystem(
        spec["q"],
        spec.get("dq", []),
        spec["mass"],
        spec["forces"],
        spec["input"],
        spec["output"],
        spec.get("parameters"),
        spec.get("internal"),
        # Several inputs: their names, if the table gives them.
        **({"inputs": spec["inputs"]} if spec.get("inputs") is not None else {}),
    )


@dataclass(frozen=True, eq=False, repr=False)
class SystemZeroDynamics(EigenSplit):
    """The zero dynamics of a :class:`MechanicalSystem` linearised at the equilibrium of a
    constant output (from :func:`stinv.zero_dynamics`).

    Attributes
    ----------
    system : MechanicalSystem or dict
        The system (a ``[system]`` table for the built-in cart-pole).
    at : float
        The constant output of the equilibrium.
    eigenvalues : numpy.ndarray
        The zero dynamics' eigenvalues, stable first.
    n_stable : int
    relative_degree : int
    decoupling : float
        ``d(y'')/du`` at the equilibrium.
    poles : numpy.ndarray
        The plant's own eigenvalues at that rest state.
    internal_names : tuple of str
    condition_number, block_residual : float
        Of the stable/unstable split.
    """

    system: Any
    at: float
    eigenvalues: np.ndarray
    n_stable: int
    relative_degree: int
    decoupling: float
    poles: np.ndarray
    internal_names: tuple[str, ...]
    condition_number: float
    block_residual: float

    def __repr__(self) -> str:
        eig = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in self.eigenvalues)
        return f"SystemZeroDynamics(at={self.at!r}, n_stable={self.n_stable}, n_unstable={self.n_unstable}, eigenvalues=[{eig}])"


def _complex(values: Any) -> np.ndarray:
    return np.asarray([complex(e["re"], e["im"]) for e in values], dtype=complex)


def robot_table(table: Mapping[str, Any]) -> Any:
    """The robot's :class:`Parameters` of a ``[system]`` table with ``kind = "robot"`` (unknown
    keys are a TypeError naming them, not silently the default robot)."""
    from .parameters import Parameters

    unknown = sorted(set(table) - {"kind", "variant", "parameters"})
    if unknown:
        raise TypeError(f"unknown key {unknown[0]!r} in a robot [system] table (keys: kind, variant, parameters)")
    return Parameters.from_dict(dict(table.get("parameters", {})), variant=table.get("variant", "printed"))


def is_table(obj: Any) -> bool:
    """Whether ``obj`` is a ``[system]`` table (a mapping with ``kind``)."""
    return isinstance(obj, Mapping) and "kind" in obj


def system_zeros(system: Any, d: Mapping[str, Any]) -> SystemZeroDynamics:
    """The zero dynamics of a plant other than the robot from the core's summary ``d`` (of
    ``stinv._core.System.zero_dynamics``; called by :func:`stinv.zero_dynamics`)."""
    return SystemZeroDynamics(
        system=system,
        at=float(d["at"]),
        eigenvalues=_complex(d["eigenvalues"]),
        n_stable=int(d["stable"]),
        relative_degree=int(d["relative_degree"]),
        decoupling=float(d["decoupling"]),
        poles=_complex(d["poles"]),
        internal_names=tuple(d["internal_names"]),
        condition_number=float(d["condition_number"]),
        block_residual=float(d["block_residual"]),
    )
