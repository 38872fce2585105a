"""Shared fixtures: the paper's case, computed once per test session."""

import pytest
import stinv


@pytest.fixture(scope="session")
def paper_inverse() -> stinv.StableInverse:
    """The exact stable inverse of the paper's trajectory with Table 1 (printed model), on the
    paper's window [0, 3] s."""
    return stinv.stable_inverse(padding=1.0)
