"""Shared fixtures: the paper's case, computed once per test session."""

import pytest
import stinv


@pytest.fixture(scope="session")
def paper_inverse() -> stinv.StableInverse:
    """The exact stable inverse of the paper's trajectory with Table 1 (printed model)."""
    return stinv.stable_inverse()
