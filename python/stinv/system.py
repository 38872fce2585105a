"""The systems stinv inverts, and the one function that turns a system argument into one.

:func:`as_system` is the only place that asks what kind of object a user passed as a system:

* nothing, a :class:`Robot`, a :class:`Parameters` or a mapping of Table 1 overrides: the
  paper's robot (a :class:`Robot`);
* a :class:`MechanicalSystem` (compiled when it was made, and reused as it is);
* a :class:`LinearSystem`, or a python-control ``StateSpace`` / ``TransferFunction``;
* a mapping with ``"kind"``, shaped like the TOML ``[system]`` table (a :class:`SystemTable`;
  ``kind = "robot"`` is a :class:`Robot`).

Every function that takes a system (:func:`stinv.stable_inverse`, :func:`stinv.zero_dynamics`,
:func:`stinv.simulate`, :func:`stinv.sweep`) calls it first, with the system as its first
argument.

Each system object holds one extension object, ``stinv._core.System`` (the core's type-erased
plant), built the first time it is needed and reused from then on (``_system``): the robot from
its parameters, a :class:`SystemTable` by the core from the table, a :class:`MechanicalSystem`
or a continuous :class:`LinearSystem` sharing the plant compiled when the object was made.
:func:`stinv.stable_inverse`, :func:`stinv.zero_dynamics` and :func:`stinv.simulate` call that
one object; only what a kind alone has (a linear plant's zeros and discrete inverse, the
robot's ``psi``) is asked of the kind. Each system also gives its own ``[system]`` table
(``_config_section()``), which :func:`stinv.sweep` sends to its workers, and the simulated
plant of a model mismatch (``_mismatch(overrides)``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Union

from . import _core
from ._held import HeldSystem
from .errors import _option_error
from .linear import LinearSystem, as_linear_system
from .mechanical import MechanicalSystem, is_table, robot_table
from .parameters import Parameters, _parameters_from_state

__all__ = ["Robot", "SystemTable", "System", "as_system"]


class Robot(Parameters, HeldSystem):
    """The paper's flexible-joint robot on a wobbly platform, as a system: the model (4) with
    the parameters of Table 1 (a :class:`Parameters` with the system's names).

    Parameters
    ----------
    variant : {"printed", "lagrangian"}, optional
        The form of the link equation of (4) (default ``"printed"``, the paper's).
    **overrides : float
        Values that replace Table 1's, by the paper's names (see :class:`Parameters`).

    Examples
    --------
    >>> import stinv
    >>> robot = stinv.Robot(k3=9.5)
    >>> robot.nstates, robot.ninputs, robot.noutputs, robot.relative_degree
    (10, 1, 1, 2)
    >>> robot.state_names[:5]
    ('x_p', 'y_p', 'theta_l', 'theta_r', 'theta_p')
    >>> stinv.as_system(stinv.Parameters(k3=9.5)) == robot
    True
    """

    __slots__ = ("_core_system",)

    #: The kind, as the ``[system]`` table names it.
    kind: str = "robot"

    def _build_system(self) -> Any:
        """The robot as a ``stinv._core.System``."""
        return _core.System.robot(self.to_dict(), self.variant)

    def _config_section(self) -> dict[str, Any]:
        """The ``[system]`` table of this robot."""
        return {"kind": "robot", "variant": self.variant, "parameters": self.to_dict()}

    def _mismatch(self, plant: Any) -> Any:
        """The simulated robot of a model mismatch: a :class:`Parameters` as it is, or a
        mapping of overrides of this robot's values (as the ``[plant]`` table)."""
        if isinstance(plant, Parameters):
            return Robot.of(plant)._system
        if isinstance(plant, Mapping):
            return Robot.of(self.parameters.replace(**dict(plant)))._system
        raise TypeError(f"plant must be stinv.Parameters or a mapping of overrides, got {type(plant).__name__}")

    def __reduce__(self):
        return (_robot_from_state, (self.to_dict(), self.variant))

    @classmethod
    def of(cls, parameters: Parameters) -> Robot:
        """The robot with these parameters (and their variant)."""
        if isinstance(parameters, Robot):
            return parameters
        return cls(variant=parameters.variant, **parameters.to_dict())

    @property
    def parameters(self) -> Parameters:
        """The parameters as a plain :class:`Parameters`."""
        return Parameters(variant=self.variant, **self.to_dict())

    @property
    def state_names(self) -> tuple[str, ...]:
        """The plant states ``(psi, psi')``, ``psi = (x_p, y_p, theta_l, theta_r, theta_p)``."""
        return tuple(_core.ROBOT_STATE_NAMES)

    @property
    def internal_names(self) -> tuple[str, ...]:
        """The internal states ``(eta, eta')``, ``eta = (x_p, y_p, theta_l - theta_r, theta_p)``."""
        return tuple(_core.ROBOT_INTERNAL_NAMES)

    @property
    def nstates(self) -> int:
        """The number of states (10)."""
        return len(_core.ROBOT_STATE_NAMES)

    @property
    def relative_degree(self) -> int:
        """The relative degree of the output (2)."""
        return 2

    def __repr__(self) -> str:
        return "Robot" + super().__repr__()[len("Parameters") :]


def _robot_from_state(values: dict[str, float], variant: str) -> Robot:
    """Unpickle a :class:`Robot` (a :class:`Parameters` unpickles as one)."""
    return Robot.of(_parameters_from_state(values, variant))


class SystemTable(dict, HeldSystem):  # type: ignore[type-arg]
    """A system given as a ``[system]`` table (a mapping with ``kind``, as in the TOML file),
    built by the core once, on first use; :func:`as_system` returns one for such a mapping.
    The table is read as it was when first used: build a new one to change it."""

    @property
    def kind(self) -> str:
        """The table's ``kind``."""
        return str(self["kind"])

    @property
    def state_names(self) -> tuple[str, ...]:
        """The names of the plant states."""
        return tuple(self._system.state_names)

    @property
    def internal_names(self) -> tuple[str, ...]:
        """The names of the internal states."""
        return tuple(self._system.internal_names)

    @property
    def nstates(self) -> int:
        """The number of states."""
        return int(self._system.nstates)

    @property
    def relative_degree(self) -> int:
        """The relative degree of the output."""
        return int(self._system.relative_degree)

    def _build_system(self) -> Any:
        """The table's plant as a ``stinv._core.System``, built by the core from the table."""
        return _core.System.table(dict(self))

    def _config_section(self) -> dict[str, Any]:
        """The table itself."""
        return dict(self)

    def _mismatch(self, plant: Any) -> Any:
        """The simulated plant of a model mismatch: the table with the parameter overrides of
        ``plant`` (a mapping, as the ``[plant]`` table's ``parameters``)."""
        if not isinstance(plant, Mapping):
            raise TypeError(f"plant must be a mapping of parameter overrides, got {type(plant).__name__}")
        if self.kind == "linear":
            raise _option_error("plant", None, "a linear plant takes no plant overrides: the simulated plant is the model")
        return _core.System.table(dict(self), {str(k): float(v) for k, v in plant.items()})

    def __reduce__(self):
        return (SystemTable, (dict(self),))


#: What :func:`as_system` returns.
System = Union[Robot, MechanicalSystem, LinearSystem, SystemTable]


def as_system(obj: Any = None, name: str = "system") -> System:
    """The system a user's argument stands for (see the module docs).

    Parameters
    ----------
    obj : optional
        ``None`` (the paper's robot), a :class:`Robot`, :class:`Parameters`, a mapping of
        Table 1 overrides, a :class:`MechanicalSystem`, a :class:`LinearSystem`, a
        python-control model, or a ``[system]`` table.
    name : str, optional
        The argument's name, for the error message.

    Raises
    ------
    TypeError
        For anything else, naming the argument and the type.

    Examples
    --------
    >>> import stinv
    >>> stinv.as_system()
    Robot()
    >>> stinv.as_system({"k3": 9.5})
    Robot(k3=9.5)
    >>> stinv.as_system({"kind": "cart-pole"}).kind
    'cart-pole'
    """
    if obj is None:
        return Robot()
    if isinstance(obj, Robot):
        return obj
    if isinstance(obj, Parameters):
        return Robot.of(obj)
    from .mimo import MimoLinearSystem
    from .mimo_mechanical import MimoMechanicalSystem

    if isinstance(obj, (MechanicalSystem, LinearSystem, SystemTable, MimoLinearSystem, MimoMechanicalSystem)):
        return obj  # as it is: its plant is built once, on first use
    if is_table(obj):
        if obj["kind"] == "robot":
            return Robot.of(robot_table(obj))
        return SystemTable(obj)
    if isinstance(obj, Mapping):
        return Robot.of(Parameters.from_dict(obj))
    linear = as_linear_system(obj)
    if linear is not None:
        return linear
    raise TypeError(
        f"{name} must be a stinv.Robot, Parameters, MechanicalSystem, LinearSystem, a python-control "
        f"model, a [system] table or None, got {type(obj).__name__}"
    )
