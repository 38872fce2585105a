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


def _cli():
    import os
    import pathlib

    env = os.environ.get("STINV_BIN")
    if env:
        return pathlib.Path(env)
    root = pathlib.Path(__file__).resolve().parents[2]
    for profile in ("release", "debug"):
        p = root / "target" / profile / "stinv"
        if p.exists():
            return p
    return None


def _roll_truth():
    """The bounded roll of the PVTOL for x moving by 1 over [1, 3] s, z held: SciPy's
    solve_bvp of eps th'' = cos(th) x'' + sin(th) (z'' + 1) on the hover manifolds."""
    a = 1.0 / np.sqrt(EPS)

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

    mesh = np.linspace(-9.0, 13.0, 2201)
    sol = solve_bvp(f, bc, mesh, np.zeros((2, mesh.size)), fun_jac=jac, tol=1e-10, max_nodes=100000)
    assert sol.success, sol.message
    return sol


def test_pvtol_toml_inverted_by_the_cli_against_solve_bvp(tmp_path):
    import pathlib
    import subprocess

    cli = _cli()
    if cli is None:
        pytest.skip("the stinv binary is not built (cargo build --release -p stinv-cli)")
    config = pathlib.Path(__file__).resolve().parents[2] / "examples" / "pvtol.toml"
    out = tmp_path / "pvtol.csv"
    run = subprocess.run(
        [str(cli), "invert", "--config", str(config), "--range", "-2", "6", "--dt", "0.01", "--out", str(out), "--json"],
        capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    import json

    summary = json.loads(run.stdout)
    assert summary["inputs"] == 2 and summary["method"] == "collocation"
    with open(out) as fh:
        header = fh.readline().strip().split(",")
    assert header == ["t", "u_d_0", "u_d_1", "y_d_0", "y_d_1", "x", "z", "th", "dx", "dz", "dth"]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    t = data[:, 0]
    assert abs(t[0] + 2.0) < 1e-12 and abs(t[-1] - 6.0) < 1e-9
    th = _roll_truth().sol(t)[0]
    ddx = septic(t, 1.0, 3.0, 1.0)[2]
    # The inputs by hand from the roll: u0 = -sin(th) x'' + cos(th) (z'' + 1), u1 = th''.
    u0 = -np.sin(th) * ddx + np.cos(th)
    u1 = (np.cos(th) * ddx + np.sin(th)) / EPS
    for got, want in ((data[:, 1], u0), (data[:, 2], u1)):
        assert np.abs(got - want).max() < 1e-6 * np.abs(want).max()
    assert np.abs(data[:, 7] - th).max() < 1e-6 * np.abs(th).max()
    np.testing.assert_allclose(data[:, 3], septic(t, 1.0, 3.0, 1.0)[0], atol=1e-15)
    assert np.all(data[:, 4] == 0.0)
    # The summary's peaks are those of the CSV's inputs (its grid is finer, over the window).
    assert np.allclose(summary["u_max"], np.abs(data[:, 1:3]).max(axis=0), rtol=1e-3)


def test_pvtol_from_sympy_is_the_string_plant_and_collocation_is_named():
    sympy = pytest.importorskip("sympy")
    from sympy.physics import mechanics as me

    x, z, th = me.dynamicsymbols("x z th")
    u0, u1, eps = sympy.symbols("u0 u1 eps")
    t = me.dynamicsymbols._t
    # Unit mass and inertia, gravity 1 (the potential z); thrust u0 along the body axis, the
    # moment u1 coupled into the lateral force by eps: the generalised forces by hand.
    lagrangian = (x.diff(t) ** 2 + z.diff(t) ** 2 + th.diff(t) ** 2) / 2 - z
    n = me.ReferenceFrame("N")
    p = me.Point("P")
    p.set_vel(n, x.diff(t) * n.x + z.diff(t) * n.y)
    body = n.orientnew("B", "Axis", [th, n.z])
    force = (-sympy.sin(th) * u0 + eps * sympy.cos(th) * u1) * n.x + (sympy.cos(th) * u0 + eps * sympy.sin(th) * u1) * n.y
    lm = me.LagrangesMethod(lagrangian, [x, z, th], forcelist=[(p, force), (body, u1 * n.z)], frame=n)
    sys = stinv.MechanicalSystem.from_sympy(lm, [u0, u1], [x, z], parameters={eps: EPS})
    assert isinstance(sys, stinv.MimoMechanicalSystem)
    assert sys.relative_degrees == (2, 2) and sys.output_names == ("x", "z")
    ref = pvtol()
    refs = [stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0), stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)]
    a = stinv.stable_inverse(sys, refs, dt=0.01, method="collocation")
    b = stinv.stable_inverse(ref, refs, dt=0.01)
    assert a.method == b.method == "collocation"
    tt = np.linspace(-2.0, 6.0, 161)
    ea, eb = a.evaluate(tt), b.evaluate(tt)
    assert np.abs(ea.u_d - eb.u_d).max() < 1e-10 * np.abs(eb.u_d).max()
    assert np.abs(ea.x_d - eb.x_d).max() < 1e-10
    # Same right-hand side at a state away from hover.
    xs, us = [0.1, -0.2, 0.4, 0.3, -0.1, 0.2], [1.1, -0.3]
    np.testing.assert_allclose(sys.rhs(xs, us), ref.rhs(xs, us), atol=1e-14)
    # Other methods are refused by name.
    for bad in ("spectral", "modal", "exact"):
        with pytest.raises(stinv.OptionError, match="collocation"):
            stinv.stable_inverse(sys, refs, method=bad)
    # A forcing that is not affine in an input is refused naming it.
    lm2 = me.LagrangesMethod(lagrangian, [x, z, th], forcelist=[(p, force + u1**2 * n.x), (body, u1 * n.z)], frame=n)
    with pytest.raises(stinv.ParameterError, match="u1"):
        stinv.MechanicalSystem.from_sympy(lm2, [u0, u1], [x, z], parameters={eps: EPS})


def test_pvtol_toml_from_python_is_the_string_plant():
    import pathlib

    text = (pathlib.Path(__file__).resolve().parents[2] / "examples" / "pvtol.toml").read_text()
    cfg = stinv.parse_config(text)
    assert isinstance(cfg.system, stinv.MimoMechanicalSystem)
    assert isinstance(cfg.trajectory, list) and len(cfg.trajectory) == 2
    a = stinv.stable_inverse(cfg.system, cfg.trajectory, dt=0.01)
    b = stinv.stable_inverse(pvtol(), [stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=1.0),
                                      stinv.SepticTrajectory(1.0, 3.0, start=0.0, height=0.0)], dt=0.01)
    tt = np.linspace(-2.0, 6.0, 81)
    assert np.abs(a.evaluate(tt).u_d - b.evaluate(tt).u_d).max() < 1e-12 * np.abs(b.u_d).max()
    with pytest.raises(stinv.ConfigError, match="2 outputs"):
        stinv.parse_config(text.split("\n[[trajectory]]")[0] + "\n[trajectory]\nkind = \"septic\"\n")
