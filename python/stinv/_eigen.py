"""Views of zero-dynamics eigenvalues shared by every zero-dynamics result (no stinv imports:
the bottom of the package's import graph)."""

from __future__ import annotations

import numpy as np

__all__ = ["EigenSplit"]


class EigenSplit:
    """The stable/unstable views of zero-dynamics eigenvalues sorted stable first (the fields
    ``eigenvalues`` and ``n_stable`` of the dataclasses that use it)."""

    eigenvalues: np.ndarray
    n_stable: int

    @property
    def stable(self) -> np.ndarray:
        """The stable eigenvalues (``Re < 0``)."""
        return self.eigenvalues[: self.n_stable]

    @property
    def unstable(self) -> np.ndarray:
        """The unstable eigenvalues (``Re > 0``): non-minimum phase when not empty."""
        return self.eigenvalues[self.n_stable :]

    @property
    def n_unstable(self) -> int:
        """Number of unstable eigenvalues (dimension of ``z2``)."""
        return len(self.eigenvalues) - self.n_stable

    @property
    def minimum_phase(self) -> bool:
        """Whether every eigenvalue is stable."""
        return self.n_unstable == 0
