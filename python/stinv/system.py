"""The systems stinv inverts, and the one function that turns a system argument into one.

:func:`as_system` is the only place that asks what kind of object a user passed as a system:

* nothing, a :class:`Robot`, a :class:`Parameters` or a mapping of Table 1 overrides: the
  paper's robot (a :class:`Robot`);
* a :class:`MechanicalSystem` (compiled when it was made, and reused as it is);
* a :class:`LinearSystem`, or a python-control ``StateSpace`` / ``TransferFunction``;
* a mapping with ``"kind"``, shaped like the TOML ``[system]`` table (a :class:`SystemTable`;
  ``kind = "robot"`` is a :class:`Robot`).

Every function that takes a system (:func:`stinv.stable_inverse`, :func:`stinv.zero_dynamics`,
:func:`stinv.simulate`) calls it first, with the system as its first argument.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Union

from . import _core
from .linear import LinearSystem, as_linear_system
from .mechanical import MechanicalSystem, is_table, robot_table
from .parameters import Parameters

__all__ = ["Robot", "SystemTable", "System", "as_system"]


class Robot(Parameters):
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

    __slots__ = ()

    #: The kind, as the ``[system]`` table names it.
    kind: str = "robot"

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
    def ninputs(self) -> int:
        """The number of inputs (1: the motor torque)."""
        return 1

    @property
    def noutputs(self) -> int:
        """The number of outputs (1: the tip angle ``theta_l - theta_p``)."""
        return 1

    @property
    def relative_degree(self) -> int:
        """The relative degree of the output (2)."""
        return 2

    def __repr__(self) -> str:
        return "Robot" + super().__repr__()[len("Parameters") :]


class SystemTable(dict):  # type: ignore[type-arg]
    """A system given as a ``[system]`` table (a mapping with ``kind``, as in the TOML file),
    built by the core on each use; :func:`as_system` returns one for such a mapping."""

    @property
    def kind(self) -> str:
        """The table's ``kind``."""
        return str(self["kind"])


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
    if isinstance(obj, (MechanicalSystem, LinearSystem)):
        return obj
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
