"""Zero dynamics from Python: Table 2 and the split."""

import numpy as np
import pytest
import stinv

TABLE_2 = sorted(
    [complex(-1.40, s * 22.76) for s in (1, -1)]
    + [complex(-1.41, s * 22.82) for s in (1, -1)]
    + [complex(6.12, s * 29.84) for s in (1, -1)]
    + [complex(-9.91, s * 27.47) for s in (1, -1)],
    key=lambda z: (z.real, z.imag),
)


def rounded(eigenvalues):
    return sorted((complex(round(z.real, 2), round(z.imag, 2)) for z in eigenvalues), key=lambda z: (z.real, z.imag))


def test_table_2():
    zd = stinv.zero_dynamics()
    assert rounded(zd.eigenvalues) == TABLE_2
    assert zd.eigenvalues.dtype == complex and zd.eigenvalues.shape == (8,)
    assert rounded(zd.stable) == [z for z in TABLE_2 if z.real < 0]
    assert rounded(zd.unstable) == [complex(6.12, -29.84), complex(6.12, 29.84)]
    assert (zd.n_stable, zd.n_unstable, zd.minimum_phase) == (6, 2, False)


def test_relative_degree_and_decoupling():
    zd = stinv.zero_dynamics()
    assert zd.relative_degree == 2
    assert zd.decoupling == pytest.approx(1.0 / stinv.Parameters().I_p, rel=1e-12)


def test_matrices_are_consistent():
    zd = stinv.zero_dynamics()
    for m in (zd.A, zd.T, zd.T_inv):
        assert isinstance(m, np.ndarray) and m.shape == (8, 8) and m.dtype == np.float64
    # Independent check of the eigenvalues with numpy.
    assert rounded(np.linalg.eigvals(zd.A)) == TABLE_2
    np.testing.assert_allclose(zd.T @ zd.T_inv, np.eye(8), atol=1e-10)
    # T^-1 A T is block diagonal: stable block, then unstable block.
    b = zd.T_inv @ zd.A @ zd.T
    ns = zd.n_stable
    assert np.abs(b[:ns, ns:]).max() < 1e-8 * np.abs(zd.A).max()
    assert np.abs(b[ns:, :ns]).max() < 1e-8 * np.abs(zd.A).max()
    assert np.all(np.linalg.eigvals(b[:ns, :ns]).real < 0)
    assert np.all(np.linalg.eigvals(b[ns:, ns:]).real > 0)
    assert zd.condition_number >= 1.0 and zd.block_residual < 1e-8


def test_x_p_pair_decouples_at_the_origin():
    # M s^2 + b1 s + k1 = 0 (design notes): a hand check.
    p = stinv.Parameters()
    roots = np.roots([p.M, p.b1, p.k1])
    zd = stinv.zero_dynamics(p)
    for r in roots:
        assert np.min(np.abs(zd.eigenvalues - r)) < 1e-9


def test_other_output_same_eigenvalues_other_vectors():
    a = stinv.zero_dynamics(at=0.0)
    b = stinv.zero_dynamics(at=0.7)
    np.testing.assert_allclose(a.eigenvalues, b.eigenvalues, rtol=1e-9)
    assert not np.allclose(a.A, b.A)


def test_lagrangian_variant_and_mapping_parameters():
    zd = stinv.zero_dynamics({"variant": "lagrangian", "k3": 9.0})
    assert zd.variant == "lagrangian" and zd.parameters.k3 == 9.0
    assert zd.n_stable + zd.n_unstable == 8


def test_non_hyperbolic_parameters_raise():
    # Without linear friction the decoupled x_p pair is j sqrt(k1/M): on the imaginary axis.
    with pytest.raises(stinv.HyperbolicityError) as info:
        stinv.zero_dynamics(stinv.Parameters(b1=0.0))
    e = info.value
    assert isinstance(e, stinv.StinvError) and not isinstance(e, ValueError)
    assert e.eigenvalue.real == pytest.approx(0.0, abs=1e-9)
    assert abs(e.eigenvalue.imag) == pytest.approx(np.sqrt(2600.0 / 5.0), rel=1e-9)


@pytest.mark.parametrize("at", [float("nan"), float("inf")])
def test_non_finite_output_raises(at):
    with pytest.raises(stinv.OptionError):
        stinv.zero_dynamics(at=at)


def test_bad_tolerance_raises():
    with pytest.raises(stinv.OptionError) as info:
        stinv.zero_dynamics(tol=2.0)
    assert info.value.name == "hyperbolicity_tol"


def test_repr_and_pickle():
    import pickle

    zd = stinv.zero_dynamics()
    assert "6.12+29.84j" in repr(zd)
    back = pickle.loads(pickle.dumps(zd))
    np.testing.assert_array_equal(back.eigenvalues, zd.eigenvalues)
    assert back.parameters == zd.parameters
