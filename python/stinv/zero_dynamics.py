"""The zero dynamics (18): relative degree, linearisation, eigenvalues (Table 2), split (23)-(24)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from ._eigen import EigenSplit
from .linear import LinearSystem, linear_zeros
from .mechanical import _complex, system_zeros
from .parameters import Parameters
from .system import Robot, as_system

__all__ = ["ZeroDynamics", "zero_dynamics", "DEFAULT_HYPERBOLICITY_TOL"]

#: Default relative hyperbolicity tolerance: an eigenvalue counts as on the imaginary axis when
#: ``|Re| < tol x spectral radius``.
DEFAULT_HYPERBOLICITY_TOL: float = float(_core.DEFAULT_HYPERBOLICITY_TOL)


@dataclass(frozen=True, eq=False, repr=False)
class ZeroDynamics(EigenSplit):
    """The zero dynamics of the robot linearised at the equilibrium of a constant output.

    Built by :func:`zero_dynamics`. Internal coordinates ``w = (eta, eta')`` with
    ``eta = (x_p, y_p, theta_l - theta_r, theta_p)``.

    Attributes
    ----------
    parameters : Parameters
        The robot's parameters (and model variant).
    at : float
        The constant output ``y = at`` of the equilibrium (rad).
    eigenvalues : numpy.ndarray
        The eight eigenvalues of :attr:`A` (complex), stable first, each group sorted by real
        then imaginary part, a conjugate pair ``+im`` first: the order of :attr:`T`'s columns.
    n_stable : int
        Number of stable eigenvalues (dimension of ``z1``).
    relative_degree : int
        Relative degree of the output (2, equations (9)-(10)).
    decoupling : float
        ``d(y'')/du`` (``1 / I_p``, equation (10)).
    A : numpy.ndarray
        The 8 x 8 linearisation ``A_eta`` of (23).
    T, T_inv : numpy.ndarray
        The split ``w = T (z1, z2)`` of (24) and its inverse: ``T``'s columns are a real basis
        of the stable subspace, then of the unstable one.
    condition_number : float
        2-norm condition number of ``T``.
    block_residual : float
        ``max |off-diagonal block of T^-1 A T| / max |A|`` (a check of the split).
    """

    parameters: Parameters
    at: float
    eigenvalues: np.ndarray
    n_stable: int
    relative_degree: int
    decoupling: float
    A: np.ndarray
    T: np.ndarray
    T_inv: np.ndarray
    condition_number: float
    block_residual: float

    @property
    def variant(self) -> str:
        """The model variant."""
        return self.parameters.variant

    def __repr__(self) -> str:
        eig = ", ".join(f"{z.real:.2f}{z.imag:+.2f}j" for z in self.eigenvalues)
        return (
            f"ZeroDynamics(at={self.at!r}, variant={self.variant!r}, relative_degree={self.relative_degree}, "
            f"n_stable={self.n_stable}, n_unstable={self.n_unstable}, eigenvalues=[{eig}])"
        )


def zero_dynamics(
    params: Any = None,
    at: float = 0.0,
    *,
    tol: float = DEFAULT_HYPERBOLICITY_TOL,
) -> Any:
    """Linearise the zero dynamics at the equilibrium of the constant output ``y = at``.

    Parameters
    ----------
    params : Robot, Parameters, mapping, MechanicalSystem, LinearSystem or python-control model, optional
        The system, as :func:`stinv.as_system` reads it: the robot (Table 1 with the printed
        model by default; a mapping is passed to :meth:`Parameters.from_dict`), a
        :class:`stinv.MechanicalSystem` or ``[system]`` table (result:
        :class:`stinv.SystemZeroDynamics`), or a linear plant, for which the result is a
        :class:`stinv.LinearZeros` (zeros, poles, relative degree: the zero dynamics of a linear
        plant do not depend on ``at``).
    at : float, optional
        The constant output (rad). The eigenvalues do not depend on it; the eigenvectors rotate
        in the ``(x_p, y_p)`` plane.
    tol : float, optional
        Relative hyperbolicity tolerance.

    Returns
    -------
    ZeroDynamics

    Raises
    ------
    HyperbolicityError
        If an eigenvalue lies on (or within ``tol`` of) the imaginary axis; ``e.eigenvalue``
        is that eigenvalue.
    ParameterError, OptionError
        For invalid parameters, a non-finite ``at`` or an invalid ``tol``.

    Examples
    --------
    Table 2 of the paper:

    >>> import stinv
    >>> zd = stinv.zero_dynamics()
    >>> [f"{z:.2f}" for z in zd.eigenvalues]  # doctest: +NORMALIZE_WHITESPACE
    ['-9.91+27.47j', '-9.91-27.47j', '-1.41+22.82j', '-1.41-22.82j',
     '-1.40+22.76j', '-1.40-22.76j', '6.12+29.84j', '6.12-29.84j']
    >>> zd.relative_degree, zd.n_stable, zd.n_unstable, zd.A.shape
    (2, 6, 2, (8, 8))
    >>> round(zd.decoupling, 12)  # 1 / I_p
    0.2
    """
    if isinstance(at, (str, bytes, bool)):
        raise TypeError(f"at must be a real number, got {at!r}")
    system = as_system(params, "params")
    if isinstance(system, LinearSystem):
        # A linear plant's zeros, poles and relative degree (discrete plants too): at does
        # not matter.
        return linear_zeros(system)
    d = system._system.zero_dynamics(float(at), float(tol))
    if not isinstance(system, Robot):
        return system_zeros(system, d)
    # The robot's: its split as well.
    return ZeroDynamics(
        parameters=system.parameters,
        at=float(d["at"]),
        eigenvalues=_complex(d["eigenvalues"]),
        n_stable=int(d["stable"]),
        relative_degree=int(d["relative_degree"]),
        decoupling=float(d["decoupling"]),
        A=d["A"],
        T=d["T"],
        T_inv=d["T_inv"],
        condition_number=float(d["condition_number"]),
        block_residual=float(d["block_residual"]),
    )
