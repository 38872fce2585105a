"""Physical parameters of the flexible-joint robot on a wobbly platform (paper, Table 1)."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

from . import _core

__all__ = ["Parameters", "PARAMETER_NAMES", "VARIANTS"]

#: The paper's names of the parameters, in Table 1 order.
PARAMETER_NAMES: tuple[str, ...] = tuple(_core.PARAMETER_NAMES)

#: The model variants: ``"printed"`` is equation (4) as printed (with the link-equation term
#: ``- m r θl'(xp' cos θl + yp' sin θl)``, what the paper simulated); ``"lagrangian"`` is the
#: model of the Lagrangian (1)-(2), where that term cancels.
VARIANTS: tuple[str, ...] = _core.VARIANTS

_DEFAULTS: dict[str, float] = dict(_core.default_parameters())

_UNITS: dict[str, str] = {
    "M": "kg",
    "m": "kg",
    "r": "m",
    "I_l": "kg m^2",
    "I_r": "kg m^2",
    "I_p": "kg m^2",
    "k1": "N/m",
    "k2": "N m/rad",
    "k3": "N m/rad",
    "b1": "N s/m",
    "b2": "N m s/rad",
    "b3": "N m s/rad",
    "b4": "N m s/rad",
}


def _as_float(name: str, value: Any) -> float:
    if isinstance(value, (str, bytes)) or isinstance(value, bool):
        raise TypeError(f"parameter {name} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise TypeError(f"parameter {name} must be a real number, got {value!r}") from None


class Parameters:
    """The thirteen physical parameters of Table 1 and the model variant.

    Immutable and validated on construction: every value finite, masses, length and inertias
    positive, springs and frictions non-negative, ``M > m`` and ``M I_l > (m r)^2`` (the
    inertia matrix positive definite).

    Parameters
    ----------
    variant : {"printed", "lagrangian"}, optional
        Which form of the link equation of (4) to use (see :data:`VARIANTS`). Default
        ``"printed"``, the paper's.
    **overrides : float
        Values that replace Table 1's, by the paper's names: ``M, m, r, I_l, I_r, I_p, k1, k2,
        k3, b1, b2, b3, b4`` (SI units: kg, m, kg m^2, N/m, N m/rad, N s/m, N m s/rad).

    Raises
    ------
    ParameterError
        For an unknown name or a value that violates its constraint; ``e.name`` names the
        parameter and ``e.value`` is its value.
    OptionError
        For an unknown variant.

    Examples
    --------
    >>> import stinv
    >>> p = stinv.Parameters(k3=9.5)
    >>> p
    Parameters(k3=9.5)
    >>> p.k3, p.M, p["I_l"]
    (9.5, 5.0, 0.6)
    >>> p == stinv.Parameters.from_dict(p.to_dict())
    True
    >>> stinv.Parameters(variant="lagrangian").variant
    'lagrangian'
    >>> stinv.Parameters(k4=1.0)
    Traceback (most recent call last):
    ...
    stinv.ParameterError: unknown parameter 'k4' (expected one of M, m, r, I_l, I_r, I_p, k1, k2, k3, b1, b2, b3, b4)
    """

    __slots__ = ("_values", "_variant")
    _values: dict[str, float]
    _variant: str

    names: tuple[str, ...] = PARAMETER_NAMES

    def __init__(self, *, variant: str = "printed", **overrides: float) -> None:
        if not isinstance(variant, str):
            raise TypeError(f"variant must be a str, got {variant!r}")
        values = {name: _as_float(name, value) for name, value in overrides.items()}
        checked = _core.check_parameters(values, variant)
        object.__setattr__(self, "_values", dict(checked))
        object.__setattr__(self, "_variant", variant)

    # -- construction -------------------------------------------------------------------------

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], variant: str | None = None) -> Parameters:
        """Build from a mapping of paper names to values (missing names keep Table 1's).

        A ``"variant"`` key in the mapping is used unless ``variant`` is given.

        Examples
        --------
        >>> import stinv
        >>> stinv.Parameters.from_dict({"k1": 2500.0, "variant": "lagrangian"})
        Parameters(k1=2500.0, variant='lagrangian')
        """
        values = dict(values)
        found = values.pop("variant", None)
        chosen = variant if variant is not None else (found if found is not None else "printed")
        return cls(variant=chosen, **values)

    def replace(self, **changes: Any) -> Parameters:
        """A copy with some values (or ``variant``) changed, validated again.

        Examples
        --------
        >>> import stinv
        >>> stinv.Parameters().replace(b3=0.05, variant="lagrangian")
        Parameters(b3=0.05, variant='lagrangian')
        """
        variant = changes.pop("variant", self._variant)
        return type(self)(variant=variant, **{**self._values, **changes})

    # -- access -------------------------------------------------------------------------------

    @property
    def variant(self) -> str:
        """The model variant, ``"printed"`` or ``"lagrangian"``."""
        return self._variant

    @property
    def overrides(self) -> dict[str, float]:
        """The values that differ from Table 1."""
        return {k: v for k, v in self._values.items() if v != _DEFAULTS[k]}

    def to_dict(self) -> dict[str, float]:
        """The thirteen values by paper name, in Table 1 order (without the variant)."""
        return dict(self._values)

    @staticmethod
    def units(name: str) -> str:
        """The SI unit of a parameter.

        Examples
        --------
        >>> import stinv
        >>> stinv.Parameters.units("k2")
        'N m/rad'
        """
        try:
            return _UNITS[name]
        except KeyError:
            raise KeyError(f"unknown parameter {name!r}") from None

    def __getattr__(self, name: str) -> float:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(
                f"'Parameters' has no attribute {name!r} (parameters: {', '.join(PARAMETER_NAMES)})"
            ) from None

    def __getitem__(self, name: str) -> float:
        try:
            return self._values[name]
        except KeyError:
            raise KeyError(f"unknown parameter {name!r}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def keys(self):
        """The paper names, in Table 1 order."""
        return self._values.keys()

    def items(self):
        """``(name, value)`` pairs, in Table 1 order."""
        return self._values.items()

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(PARAMETER_NAMES))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Parameters are immutable; use p.replace({name}=...) for a modified copy")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("Parameters are immutable")

    # -- comparison, display, pickling --------------------------------------------------------

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Parameters):
            return NotImplemented
        return self._variant == other._variant and self._values == other._values

    def __hash__(self) -> int:
        return hash((self._variant, tuple(self._values.items())))

    def __repr__(self) -> str:
        parts = [f"{k}={v!r}" for k, v in self.overrides.items()]
        if self._variant != "printed":
            parts.append(f"variant={self._variant!r}")
        return f"Parameters({', '.join(parts)})"

    def table(self) -> str:
        """All values with their units, one per line (like Table 1).

        Examples
        --------
        >>> import stinv
        >>> print(stinv.Parameters().table().splitlines()[0])
        M    = 5 kg
        """
        return "\n".join(f"{k:<4} = {v:g} {_UNITS[k]}" for k, v in self._values.items())

    def __reduce__(self):
        return (_parameters_from_state, (dict(self._values), self._variant))

    def __copy__(self) -> Parameters:
        return self

    def __deepcopy__(self, memo: dict) -> Parameters:
        return self


def _parameters_from_state(values: dict[str, float], variant: str) -> Parameters:
    return Parameters(variant=variant, **values)


def _resolve(params: Parameters | Mapping[str, Any] | None) -> Parameters:
    """``None`` -> Table 1; a mapping -> :meth:`Parameters.from_dict`."""
    if params is None:
        return Parameters()
    if isinstance(params, Parameters):
        return params
    if isinstance(params, Mapping):
        return Parameters.from_dict(params)
    raise TypeError(f"params must be stinv.Parameters, a mapping or None, got {type(params).__name__}")
