"""Closed loops of plants with several inputs and outputs (issue 23), ``u = u_d + K (x_d - x)``,
against truths that share no code with the core: the LQR gains against SciPy's
``solve_continuous_are`` on linearisations written out by hand, the PVTOL's run from a
perturbed start against SciPy's ``solve_ivp`` of the same closed loop written out here (the
inverse's samples as ``u_d`` and ``x_d``), the 2 x 2 linear plant's error against
``expm((A - B K) t) e0``, and the refusals by message."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline
from scipy.linalg import expm, solve_continuous_are

import stinv

EPS = 0.1
A2 = np.diag([-1.0, -3.0, -1.0])
B2 = np.array([[1.0, 0.0], [0.0, 2.0], [0.0, 1.0]])
C2 = np.array([[1.0, 1.0, 0.0], [1.0, 0.0, 1.0]])


def pvtol():
    return stinv.MechanicalSystem(
        q=["x", "z", "th"], dq=["dx", "dz", "dth"],
        mass=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], forces=[0, 1, 0],
        input=[["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]],
        output=["x", "z"], parameters={"eps": EPS}, inputs=["thrust", "moment"])


def pvtol_refs():
    return [stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0),
            stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)]


def refs_2x2():
    return [stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0),
            stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=0.0)]


def care_gain(a, b, q, r):
    x = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ x)


def test_lqr_of_the_2x2_plant_is_scipys_riccati_solution():
    g = stinv.MimoLinearSystem(A2, B2, C2)
    q = np.diag([1.0, 2.0, 3.0])
    r = np.array([[1.0, 0.2], [0.2, 2.0]])
    run = stinv.simulate(g, trajectory=refs_2x2(), lqr={"q": [1.0, 2.0, 3.0], "r": r}, dt=0.01)
    assert run.feedback == "lqr" and run.gains.shape == (2, 3)
    k = care_gain(A2, B2, q, r)
    assert np.max(np.abs(run.gains - k)) < 1e-10 * np.max(np.abs(k))
    # R as a list is its diagonal; a full Q is taken as it is.
    qf = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.0], [0.0, 0.0, 1.0]])
    run = stinv.simulate(g, trajectory=refs_2x2(), lqr={"q": qf, "r": [0.5, 3.0]}, dt=0.01)
    k = care_gain(A2, B2, qf, np.diag([0.5, 3.0]))
    assert np.max(np.abs(run.gains - k)) < 1e-10 * np.max(np.abs(k))


def pvtol_linearisation_at_hover():
    """x'' = -sin(th) u1 + eps cos(th) u2, z'' = cos(th) u1 + eps sin(th) u2 - 1, th'' = u2 at
    th = 0, u = (1, 0), by hand."""
    a = np.zeros((6, 6))
    a[0:3, 3:6] = np.eye(3)
    a[3, 2] = -1.0  # d x'' / d th = -cos(0) u1
    b = np.zeros((6, 2))
    b[3, 1] = EPS
    b[4, 0] = 1.0
    b[5, 1] = 1.0
    return a, b


def pvtol_closed_loop(k, x0, span):
    """The PVTOL closed loop with SciPy, written out here: the inverse's samples (every 2 ms)
    as u_d and x_d through cubic splines, the plant by hand."""
    inv = stinv.stable_inverse(pvtol(), pvtol_refs(), dt=0.002, t=span)
    ud = CubicSpline(inv.t, inv.u_d)
    xd = CubicSpline(inv.t, inv.x_d)

    def rhs(t, s):
        u = ud(t) + k @ (xd(t) - s)
        th = s[2]
        acc = [-np.sin(th) * u[0] + EPS * np.cos(th) * u[1],
               np.cos(th) * u[0] + EPS * np.sin(th) * u[1] - 1.0,
               u[1]]
        return np.concatenate([s[3:], acc])

    return inv, rhs


def test_pvtol_under_lqr_from_a_perturbed_start_matches_solve_ivp_and_converges():
    q = np.diag([10.0, 10.0, 1.0, 1.0, 1.0, 1.0])
    r = np.eye(2)
    x0 = [0.1, -0.05, 0.05, 0.0, 0.0, 0.0]
    span = (-2.0, 8.0)
    run = stinv.simulate(pvtol(), trajectory=pvtol_refs(), t_start=span[0], t_end=span[1], dt=0.01,
                         x0=x0, lqr={"q": np.diag(q), "r": r})
    assert isinstance(run, stinv.MimoSimulation)
    assert run.input_names == ("thrust", "moment") and run.output_names == ("x", "z")
    a, b = pvtol_linearisation_at_hover()
    k = care_gain(a, b, q, r)
    assert np.max(np.abs(run.gains - k)) < 1e-9 * np.max(np.abs(k))
    inv, rhs = pvtol_closed_loop(k, x0, span)
    sol = solve_ivp(rhs, span, x0, method="DOP853", rtol=1e-11, atol=1e-12, t_eval=run.t, max_step=0.01)
    assert sol.success
    # The same closed loop: states agree to the spline's interpolation of the samples.
    assert np.max(np.abs(sol.y.T - run.x)) < 1e-6, np.max(np.abs(sol.y.T - run.x))
    # Converges: starts at the perturbation, bounded, and decays through the move.
    e = np.abs(run.error).max(axis=1)
    assert abs(e[0] - 0.1) < 1e-12 and np.max(e) < 0.2
    # The slowest closed-loop pole at hover (SciPy's design) sets the decay.
    slowest = -np.max(np.linalg.eigvals(a - b @ k).real)
    assert 0.5 < slowest < 1.0
    w = [np.max(e[(run.t >= lo) & (run.t <= lo + 2.0)]) for lo in (-2.0, 2.0, 6.0)]
    assert w[1] < w[0] / 2.0 and w[2] < w[1] / 2.0, w
    assert np.max(run.final_abs_error) < 1e-3 and not run.diverged
    assert run.u_max.shape == (2,) and run.max_abs_error.shape == (2,)


def test_the_2x2_feedforward_tracks_and_the_error_is_the_closed_loop_exponential():
    g = stinv.MimoLinearSystem(A2, B2, C2)
    k = np.array([[1.0, 0.5, -0.2], [0.3, 2.0, 1.0]])
    for gains in (np.zeros((2, 3)), k):
        run = stinv.simulate(g, trajectory=refs_2x2(), gains=gains, t_start=-2.0, t_end=6.0, dt=0.01)
        assert np.max(run.max_abs_error) < 1e-6  # the integrator's global error (2e-7)
        assert np.allclose(run.u[-1], [3.0, -3.0], atol=1e-5)
    e0 = np.array([0.3, -0.2, 0.5])
    inv = stinv.stable_inverse(g, refs_2x2(), dt=0.01)
    x0 = inv.evaluate(-1.0).x_d[0] + e0
    run = stinv.simulate(g, trajectory=refs_2x2(), gains=k, t_start=-1.0, t_end=5.0, dt=0.01,
                         x0=x0, rtol=1e-11, atol=1e-13)
    want = np.array([expm((A2 - B2 @ k) * (t + 1.0)) @ e0 for t in run.t])
    assert np.max(np.abs(run.x - run.x_d - want)) < 1e-9
    # y is C x: the outputs written out.
    assert np.max(np.abs(run.y - run.x @ C2.T)) < 1e-14


def test_python_control_mimo_state_space_and_a_configuration_run_too():
    control = pytest.importorskip("control")
    run = stinv.simulate(control.ss(A2, B2, C2, np.zeros((2, 2))), trajectory=refs_2x2(),
                         gains=np.zeros((2, 3)), dt=0.01)
    assert np.max(run.max_abs_error) < 1e-6
    cfg = stinv.parse_config(open(_example("mimo2x2.toml")).read())
    run = cfg.simulate()
    assert isinstance(run, stinv.MimoSimulation) and run.feedback == "gains"
    assert run.x.shape[1] == 3 and run.y.shape[1] == 2


def _example(name):
    import pathlib

    return pathlib.Path(__file__).resolve().parents[2] / "examples" / name


def test_bad_shapes_are_refused_naming_rows_and_columns():
    g = stinv.MimoLinearSystem(A2, B2, C2)
    with pytest.raises(stinv.OptionError, match=r"K is 1 x 3, but the plant needs 2 x 3"):
        stinv.simulate(g, trajectory=refs_2x2(), gains=[1.0, 2.0, 3.0])
    with pytest.raises(stinv.OptionError, match=r"K is 2 x 2, but the plant needs 2 x 3"):
        stinv.simulate(g, trajectory=refs_2x2(), gains=np.eye(2))
    with pytest.raises(stinv.OptionError, match=r"R is 1 x 3, but the plant needs 2 x 2"):
        stinv.simulate(g, trajectory=refs_2x2(), lqr={"r": [1.0, 1.0, 1.0]})
    with pytest.raises(stinv.OptionError, match="2 outputs needs a list of 2 trajectories"):
        stinv.simulate(g, trajectory=refs_2x2()[0])
    with pytest.raises(stinv.OptionError, match="discrete"):
        stinv.simulate(stinv.MimoLinearSystem(0.5 * np.eye(3), B2, C2, dt=0.1), trajectory=refs_2x2())
