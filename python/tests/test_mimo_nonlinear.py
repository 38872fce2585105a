"""Nonlinear plants with several inputs and outputs (stinv.MechanicalSystem with an input
matrix) against truths that share no code with the solver: SciPy's ``solve_bvp`` on the PVTOL's
roll equation written out by hand, its inputs by hand, hover by hand, and a forward simulation
with SciPy's ``solve_ivp`` of the plant written out here."""

import pickle

import numpy as np
import pytest
from scipy.integrate import solve_bvp, solve_ivp

import stinv

EPS = 0.1


def pvtol(eps=EPS, **kw):
    return stinv.MechanicalSystem(
        q=["x", "z", "th"], dq=["dx", "dz", "dth"],
        mass=[[1, 0, 0], [0, 1, 0], [0, 0, 1]], forces=[0, 1, 0],
        input=[["-sin(th)", "eps*cos(th)"], ["cos(th)", "eps*sin(th)"], [0, 1]],
        output=["x", "z"], parameters={"eps": eps}, **kw)


def septic(t, t0, tf, h):
    """y, y', y'' of the septic move by h over [t0, tf], written out."""
    T = tf - t0
    s = np.clip((np.asarray(t, float) - t0) / T, 0.0, 1.0)
    y = h * (35 * s**4 - 84 * s**5 + 70 * s**6 - 20 * s**7)
    dy = h / T * (140 * s**3 - 420 * s**4 + 420 * s**5 - 140 * s**6)
    ddy = h / T**2 * (420 * s**2 - 1680 * s**3 + 2100 * s**4 - 840 * s**5)
    return y, dy, ddy


def test_pvtol_against_solve_bvp_of_the_roll_equation():
    sys = pvtol()
    assert isinstance(sys, stinv.MimoMechanicalSystem)
    assert sys.relative_degrees == (2, 2) and sys.internal_names == ("th", "dth")
    x = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0)
    z = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)
    r = stinv.stable_inverse(sys, [x, z], dt=0.005)
    assert r.method == "collocation" and r.u_d.shape == (len(r.t), 2)
    # eps th'' = cos(th) x'' + sin(th) (z'' + 1); at -inf on the unstable manifold of hover
    # (th' = a th), at +inf on the stable one (th' = -a th), a = 1/sqrt(eps).
    a = 1.0 / np.sqrt(EPS)
    ta, tb = -9.0, 13.0

    def f(t, w):
        ddx = septic(t, 1.0, 3.0, 1.0)[2]
        return np.vstack([w[1], (np.cos(w[0]) * ddx + np.sin(w[0])) / EPS])

    def bc(wa, wb):
        return np.array([wa[1] - a * wa[0], wb[1] + a * wb[0]])

    def jac(t, w):
        ddx = septic(t, 1.0, 3.0, 1.0)[2]
        j = np.zeros((2, 2, t.size))
        j[0, 1] = 1.0
        j[1, 0] = (-np.sin(w[0]) * ddx + np.cos(w[0])) / EPS
        return j

    mesh = np.linspace(ta, tb, 2201)
    sol = solve_bvp(f, bc, mesh, np.zeros((2, mesh.size)), fun_jac=jac, tol=1e-10, max_nodes=100000)
    assert sol.success, sol.message
    t = np.linspace(-1.0, 5.0, 241)
    e = r.evaluate(t)
    th = sol.sol(t)[0]
    peak = np.abs(th).max()
    assert peak > 0.5  # a large bank: the nonlinearity matters
    assert np.abs(e.x_d[:, 2] - th).max() < 1e-10 * peak  # measured 5e-12
    # The inputs by hand from th: u0 = -sin(th) x'' + cos(th) (z'' + 1), u1 = th''.
    ddx = septic(t, 1.0, 3.0, 1.0)[2]
    u0 = -np.sin(th) * ddx + np.cos(th)
    u1 = (np.cos(th) * ddx + np.sin(th)) / EPS
    assert np.abs(e.u_d[:, 0] - u0).max() < 1e-6
    assert np.abs(e.u_d[:, 1] - u1).max() < 1e-6 * np.abs(u1).max()
    # Hover far away: thrust 1, no moment.
    far = r.evaluate([-40.0, 60.0]).u_d
    assert np.allclose(far, [[1.0, 0.0], [1.0, 0.0]], atol=1e-12)


def test_pvtol_tracked_by_scipy_simulation_of_the_plant():
    sys = pvtol()
    x = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0)
    z = stinv.SepticTrajectory(1.2, 2.5, start=0.0, height=-0.3)
    r = stinv.stable_inverse(sys, [x, z], dt=0.01)

    def plant(t, s):
        u = r.evaluate(t).u_d[0]
        th = s[2]
        return [s[3], s[4], s[5], -np.sin(th) * u[0] + EPS * np.cos(th) * u[1],
                np.cos(th) * u[0] + EPS * np.sin(th) * u[1] - 1.0, u[1]]

    x0 = r.evaluate(0.5).x_d[0]
    sim = solve_ivp(plant, (0.5, 3.5), x0, rtol=1e-12, atol=1e-12, dense_output=True)
    t = np.linspace(0.5, 3.5, 61)
    y = sim.sol(t)[:2].T
    want = np.column_stack([septic(t, 1.0, 3.0, 1.0)[0], septic(t, 1.2, 2.5, -0.3)[0]])
    assert np.abs(y - want).max() < 1e-6
    # The plant's own rhs agrees with the one written here.
    s = r.evaluate(2.0)
    assert np.allclose(sys.rhs(s.x_d[0], s.u_d[0]), plant(2.0, s.x_d[0]), atol=1e-12)


def test_errors_and_pickling():
    sys = pvtol()
    x = stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0)
    with pytest.raises(stinv.OptionError, match="2 trajectories"):
        stinv.stable_inverse(sys, x)
    with pytest.raises(stinv.OptionError, match="does not apply"):
        stinv.stable_inverse(sys, [x, x], replay=False)
    with pytest.raises(stinv.OptionError, match="method"):
        stinv.stable_inverse(sys, [x, x], method="spectral")
    with pytest.raises(stinv.ParameterError, match="condition number"):
        stinv.MechanicalSystem(q=["a", "b"], dq=["da", "db"], mass=[[1, 0], [0, 1]], forces=[0, 0],
                               input=[[1, 2], [2, 4]], output=["a", "b"])
    with pytest.raises(stinv.ParameterError, match="rows of 2 entries"):
        stinv.MechanicalSystem(q=["a", "b", "c"], dq=["da", "db", "dc"], mass=np.eye(3).tolist(), forces=[0, 0, 0],
                               input=[[1, 0], [0], [0, 1]], output=["a", "b"])
    with pytest.raises(stinv.OptionError, match="SISO"):
        stinv.zero_dynamics(sys)
    r = stinv.stable_inverse(sys, [x, stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)], dt=0.05)
    back = pickle.loads(pickle.dumps(r))
    assert np.array_equal(back.u_d, r.u_d)
    assert np.array_equal(back.evaluate([0.3, 2.0]).u_d, r.evaluate([0.3, 2.0]).u_d)
    assert pickle.loads(pickle.dumps(sys)).output_names == ("x", "z")
