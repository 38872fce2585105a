"""What every system class of the package shares (:class:`stinv.Robot`,
:class:`stinv.MechanicalSystem`, :class:`stinv.LinearSystem`, :class:`stinv.SystemTable`): one
input and one output, in python-control's names, and the ``stinv._core.System`` it holds,
built on first use (by the class's ``_build_system``) and kept."""

from __future__ import annotations

from typing import Any


class HeldSystem:
    """Mixin of the system classes (see the module docs)."""

    __slots__ = ()

    def _build_system(self) -> Any:  # pragma: no cover - every system class defines it
        raise NotImplementedError

    @property
    def _system(self) -> Any:
        """The plant as a ``stinv._core.System``, built on first use and kept."""
        built = getattr(self, "_core_system", None)
        if built is None:
            built = self._build_system()
            # (object.__setattr__: Robot, a Parameters, refuses attribute assignment)
            object.__setattr__(self, "_core_system", built)
        return built

    @property
    def ninputs(self) -> int:
        """The number of inputs (1: stinv's plants are SISO; python-control's name)."""
        return 1

    @property
    def noutputs(self) -> int:
        """The number of outputs (1; python-control's name)."""
        return 1
