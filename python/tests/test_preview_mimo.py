"""stinv.PreviewInverse on square MIMO discrete plants against the exact discrete stable inverse
(stinv.stable_inverse of the same system, backward recursions over the whole reference) and the
plant's own difference equation."""

import math

import numpy as np
import pytest

import stinv

DT = 0.01

# Delays (1, 2) (c_2 B = 0), transmission zeros 1.91038787 and -0.41038787 (Rosenbrock pencil).
A = [
    [0.5, 0.1, 0.0, 0.0, 0.2],
    [0.0, 0.3, 1.0, 0.0, 0.0],
    [0.0, 0.0, 0.6, 0.2, 0.0],
    [0.1, 0.0, 0.0, 0.7, 0.0],
    [0.0, 0.0, 0.3, 0.0, -0.4],
]
B = [[1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [0.5, 0.0], [0.0, 0.3]]
C = [[1.0, 0.0, 0.0, -1.5, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0]]
ZERO = 1.91038787


def plant():
    return stinv.MimoLinearSystem(A, B, C, dt=DT)


def exact(system):
    """y_1 moves by 1 over [1, 2] s, y_2 by -0.5 over [1.5, 3] s."""
    y1 = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    y2 = stinv.SepticTrajectory(1.5, 3.0, start=0.0, height=-0.5)
    return stinv.stable_inverse(system, [y1, y2])


def test_a_long_preview_equals_the_exact_stable_inverse():
    system = plant()
    assert system.relative_degrees == (1, 2)
    r = exact(system)
    inv = stinv.PreviewInverse(system, preview=60)  # 1.91^-60 = 1.5e-17
    assert inv.delays == (1, 2) and inv.latency == 60
    u = inv.run(r.y_d)
    assert u.shape == r.u_d.shape == (len(r.t), 2)
    peak = np.max(np.abs(r.u_d))
    assert np.max(np.abs(u - r.u_d)) <= 1e-9 * peak
    assert np.min(np.max(np.abs(r.u_d), axis=0)) > 0.1  # both inputs move


def test_the_error_ratio_of_two_previews_is_the_zero_modulus():
    # The error is |z_u|^-N G(k + N) with G independent of N (a real unstable zero).
    system = plant()
    r = exact(system)
    err = lambda n: np.max(np.abs(stinv.PreviewInverse(system, preview=n).run(r.y_d) - r.u_d))
    assert err(4) / err(9) == pytest.approx(ZERO**5, rel=1e-6)


def test_push_gives_the_inputs_of_run_preview_samples_later():
    system = plant()
    r = exact(system)
    n = 20
    inv = stinv.PreviewInverse(system, preview=n)
    by_run = inv.run(r.y_d)
    got = []
    for i, y in enumerate(list(r.y_d) + [r.y_d[-1]] * n):
        u = inv.push(y)
        if i < n:
            assert u is None
        else:
            assert u.shape == (2,)
            got.append(u)
    np.testing.assert_array_equal(np.array(got), by_run)
    inv.reset()
    assert inv.pushed == 0 and inv.push([0.0, 0.0]) is None
    # A list of values works as well as an array.
    assert inv.pushed == 1


def test_the_plant_driven_by_the_stream_tracks_the_reference():
    system = plant()
    r = exact(system)
    u = stinv.PreviewInverse(system, preview=80).run(r.y_d)
    a, b, c = (np.array(m) for m in (A, B, C))
    x = r.x_d[0].copy()  # the exact inverse's state at the window's start
    worst = 0.0
    for yk, uk in zip(r.y_d, u):
        worst = max(worst, np.max(np.abs(c @ x - yk)))
        x = a @ x + b @ uk
    assert worst < 1e-10


def test_a_python_control_discrete_state_space_is_accepted():
    control = pytest.importorskip("control")
    ss = control.ss(np.array(A), np.array(B), np.array(C), np.zeros((2, 2)), DT)
    r = exact(plant())
    u = stinv.PreviewInverse(ss, preview=60).run(r.y_d)
    assert np.max(np.abs(u - r.u_d)) <= 1e-9 * np.max(np.abs(r.u_d))
    n = stinv.PreviewInverse.preview_for_tolerance(ss, 1e-6)
    assert n == 2 + math.ceil(math.log(1e6) / math.log(ZERO))


def test_the_kernel_blocks():
    inv = stinv.PreviewInverse(plant(), preview=10)
    k = inv.kernel
    assert k.shape == (11, 2, 2)
    # At rest the inverse is G(1)^-1: the blocks sum to it (the stable part's share aside,
    # checked through the stream instead): a constant reference gives G(1)^-1 y.
    g1 = plant().dcgain()
    u = inv.run(np.tile([1.0, 2.0], (30, 1)))
    np.testing.assert_allclose(u[-1], np.linalg.solve(g1, [1.0, 2.0]), rtol=1e-10)


def test_errors_name_the_value():
    system = plant()
    with pytest.raises(stinv.ParameterError, match="preview = 1 samples is shorter"):
        stinv.PreviewInverse(system, preview=1)
    with pytest.raises(stinv.ParameterError, match="continuous") as e:
        stinv.PreviewInverse(stinv.MimoLinearSystem(A, B, C), preview=5)
    assert e.value.name == "system"
    inv = stinv.PreviewInverse(system, preview=3)
    inv.push([0.0, 0.0])
    with pytest.raises(stinv.TrajectoryError, match="sample 1 has 3 values; the plant has 2 outputs"):
        inv.push([0.0, 1.0, 2.0])
    with pytest.raises(stinv.TrajectoryError, match="output 1 = NaN") as e:
        inv.push([0.0, float("nan")])
    assert e.value.index == 1 and e.value.output == 1
    assert inv.pushed == 1
    with pytest.raises(stinv.TrajectoryError, match=r"shape \(K, 2\), got shape \(5,\)"):
        inv.run(np.zeros(5))
    with pytest.raises(stinv.TrajectoryError, match="output 0 = inf"):
        inv.run([[0.0, 0.0], [math.inf, 0.0]])
    with pytest.raises(stinv.ParameterError):
        stinv.PreviewInverse.preview_for_tolerance(system, 2.0)
