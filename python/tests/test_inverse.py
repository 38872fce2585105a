"""The stable inverse from Python: shapes, an independent replay with SciPy, diagnostics,
evaluation, pickling, progress callbacks and the GIL."""

import math
import pickle
import threading
import time

import numpy as np
import pytest
import stinv

scipy_integrate = pytest.importorskip("scipy.integrate")


# -- equation (4), written out from the paper, independently of the Rust model ----------------


def plant_rhs(params: stinv.Parameters, x: np.ndarray, u: float) -> np.ndarray:
    """(psi, psi')' for equation (4) as printed (the ``printed`` variant; the ``lagrangian``
    variant drops the last term of the link equation, which the Lagrangian (1)-(2) cancels):

    M xp'' - m r (tl'' sin tl + tl'^2 cos tl) + b1 xp' + k1 xp = 0
    M yp'' + m r (tl'' cos tl - tl'^2 sin tl) + b1 yp' + k1 yp = 0
    I_l tl'' - m r (xp'' sin tl - yp'' cos tl) + b3 (tl' - tr') + k3 (tl - tr)
        - m r tl' (xp' cos tl + yp' sin tl) = 0
    I_r tr'' - b3 (tl' - tr') - k3 (tl - tr) + b4 (tr' - tp') = u
    I_p tp'' + b2 tp' + k2 tp - b4 (tr' - tp') = -u
    """
    M, m, r = params.M, params.m, params.r
    I_l, I_r, I_p = params.I_l, params.I_r, params.I_p
    k1, k2, k3 = params.k1, params.k2, params.k3
    b1, b2, b3, b4 = params.b1, params.b2, params.b3, params.b4
    xp, yp, tl, tr, tp, dxp, dyp, dtl, dtr, dtp = x
    s, c = math.sin(tl), math.cos(tl)
    mr = m * r
    mass = np.array(
        [
            [M, 0.0, -mr * s, 0.0, 0.0],
            [0.0, M, mr * c, 0.0, 0.0],
            [-mr * s, mr * c, I_l, 0.0, 0.0],
            [0.0, 0.0, 0.0, I_r, 0.0],
            [0.0, 0.0, 0.0, 0.0, I_p],
        ]
    )
    rhs = np.array(
        [
            mr * dtl**2 * c - b1 * dxp - k1 * xp,
            mr * dtl**2 * s - b1 * dyp - k1 * yp,
            -b3 * (dtl - dtr)
            - k3 * (tl - tr)
            + (mr * dtl * (dxp * c + dyp * s) if params.variant == "printed" else 0.0),
            u + b3 * (dtl - dtr) + k3 * (tl - tr) - b4 * (dtr - dtp),
            -u - b2 * dtp - k2 * tp + b4 * (dtr - dtp),
        ]
    )
    return np.concatenate([x[5:], np.linalg.solve(mass, rhs)])


def output(x: np.ndarray) -> np.ndarray:
    """y = theta_l - theta_p."""
    return x[2] - x[4]


def replay_error(result: stinv.StableInverse) -> float:
    """Integrate (4) open loop from the desired state at t_start with u_d(t) from
    ``result.evaluate``, piecewise between the trajectory's breakpoints (u_d has a kink there),
    and return max |y - y_d| on a dense grid."""
    return replay_error_with(result, result.parameters)


def replay_error_with(result: stinv.StableInverse, params: stinv.Parameters) -> float:
    """As :func:`replay_error`, with the plant's parameters (and variant) ``params``."""
    tr = result.trajectory
    x = result.evaluate(result.t_start).x
    worst = 0.0
    edges = [result.t_start, tr.t0, tr.tf, result.t_end]
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        sol = scipy_integrate.solve_ivp(
            lambda t, x: plant_rhs(params, x, result.evaluate(t).u_d),
            (a, b),
            x,
            method="DOP853",
            rtol=1e-11,
            atol=1e-12,
            dense_output=True,
        )
        assert sol.success, sol.message
        grid = np.linspace(a, b, 401)
        y = output(sol.sol(grid))
        worst = max(worst, float(np.max(np.abs(y - tr(grid)))))
        x = sol.y[:, -1]
    return worst


# -- shapes and diagnostics --------------------------------------------------------------------


def test_arrays_have_the_right_shapes(paper_inverse):
    r = paper_inverse
    n = 3001
    assert (r.t_start, r.t_end) == (0.0, 3.0)
    assert r.t.shape == r.y_d.shape == r.u_d.shape == (n,)
    assert r.psi.shape == r.dpsi.shape == (n, 5)
    assert r.x.shape == (n, 10) and r.w.shape == (n, 8)
    assert all(a.dtype == np.float64 for a in (r.t, r.y_d, r.psi, r.dpsi, r.w, r.u_d))
    np.testing.assert_allclose(np.diff(r.t), 1e-3, rtol=1e-9)
    assert r.t[0] == 0.0 and r.t[-1] == 3.0
    np.testing.assert_allclose(r.y_d, r.trajectory(r.t), atol=1e-15)
    # The output of the desired state is y_d (equation (21)).
    np.testing.assert_allclose(r.psi[:, 2] - r.psi[:, 4], r.y_d, atol=1e-12)
    np.testing.assert_allclose(r.dpsi[:, 2] - r.dpsi[:, 4], r.dy_d, atol=1e-12)
    # w = (eta, eta'), eta = (x_p, y_p, theta_l - theta_r, theta_p).
    np.testing.assert_allclose(r.w[:, 2], r.psi[:, 2] - r.psi[:, 3], atol=1e-12)
    np.testing.assert_allclose(r.w[:, 3], r.psi[:, 4], atol=1e-12)


def test_diagnostics(paper_inverse):
    r = paper_inverse
    assert r.converged is True and r.termination == "converged" and r.method == "exact"
    assert isinstance(r.iterations, int) and 1 < r.iterations <= 60
    assert r.changes.shape == (r.iterations,) and r.changes[-1] <= r.options["tol"]
    assert r.rhs_evals > 0 and r.steps > 0
    assert r.replay_max_error is not None and r.replay_max_error < 1e-8
    assert r.u_max == pytest.approx(np.max(np.abs(r.u_d)), rel=1e-3)
    assert r.n_stable == 6 and r.T.shape == (8, 8)
    assert r.options["method"] == "auto" and r.options["rtol"] == 1e-10
    assert "StableInverse" in repr(r)


def test_bounded_and_at_rest_at_the_window_ends(paper_inverse):
    r = paper_inverse
    assert np.all(np.isfinite(r.x)) and np.all(np.isfinite(r.u_d))
    # Before t0 the stable inverse is pre-actuation, not rest; but it decays to the
    # equilibria at both ends of the padded window.
    assert np.max(np.abs(r.w[0])) < 1e-2 and np.max(np.abs(r.w[-1])) < 1e-2


# -- the replay with an independent integration of (4) -----------------------------------------


def test_exact_inverse_replays_y_d_through_scipy(paper_inverse):
    err = replay_error(paper_inverse)
    assert err < 1e-6, err


def test_lagrangian_inverse_replays_through_scipy():
    r = stinv.stable_inverse(stinv.Parameters(variant="lagrangian"), stinv.SepticTrajectory(height=1.0), dt=0.01)
    assert replay_error(r) < 1e-6
    # The independent model is not the Rust one: the printed plant does not follow this inverse.
    printed = stinv.Parameters(variant="printed")
    assert replay_error_with(r, printed) > 1e-5


def test_paper_method_does_not_replay_exactly():
    r = stinv.stable_inverse(method="paper", dt=0.01)
    assert r.method == "paper" and r.converged
    assert r.replay_max_error > 1e-5  # the paper's scheme is an approximation


# -- evaluate ----------------------------------------------------------------------------------


def test_evaluate_scalar_and_array(paper_inverse):
    r = paper_inverse
    s = r.evaluate(1.5)
    assert isinstance(s.t, float) and isinstance(s.u_d, float) and isinstance(s.y_d, float)
    assert s.x.shape == (10,) and s.psi.shape == (5,) and s.dpsi.shape == (5,) and s.w.shape == (8,)
    i = 1500
    np.testing.assert_allclose(s.x, r.x[i], atol=1e-12)
    assert s.u_d == pytest.approx(r.u_d[i], abs=1e-12)
    grid = r.t[::100].reshape(31)
    e = r.evaluate(grid)
    np.testing.assert_allclose(e.u_d, r.u_d[::100], atol=1e-12)
    np.testing.assert_allclose(e.w, r.w[::100], atol=1e-12)
    e2 = r.evaluate(np.array([[0.25, 0.5], [1.0, 2.75]]))
    assert e2.x.shape == (2, 2, 10) and e2.psi.shape == (2, 2, 5) and e2.u_d.shape == (2, 2)
    assert r.evaluate([]).x.shape == (0, 10)


def test_evaluate_outside_the_window_follows_the_tails(paper_inverse):
    r = paper_inverse
    inside = r.evaluate([0.0, 3.0])
    near = r.evaluate([-1e-9, 3.0 + 1e-9])
    # Continuous to the iteration's threshold (tol = 1e-8): the tails start from the converged
    # halves, whose boundary conditions hold to that accuracy.
    np.testing.assert_allclose(near.w, inside.w, atol=1e-8)
    far = r.evaluate([-5.0, 20.0])
    assert np.all(np.abs(far.w) < 1e-6 * np.abs(inside.w).max())
    np.testing.assert_allclose(far.y_d, [0.0, 2.0])


def test_evaluate_nan_raises(paper_inverse):
    with pytest.raises(stinv.OptionError) as info:
        paper_inverse.evaluate(float("nan"))
    assert info.value.name == "t"


def test_state_names(paper_inverse):
    r = paper_inverse
    np.testing.assert_array_equal(r.state("x_p"), r.psi[:, 0])
    np.testing.assert_array_equal(r.state("theta_rp"), r.psi[:, 3] - r.psi[:, 4])
    with pytest.raises(KeyError):
        r.state("z")


# -- pickling ----------------------------------------------------------------------------------


def test_result_pickles_and_evaluates_after_unpickling(paper_inverse):
    r = paper_inverse
    data = pickle.dumps(r)
    back = pickle.loads(data)
    assert back._handle is None  # the Rust handle is not pickled ...
    for name in ("t", "y_d", "psi", "dpsi", "w", "u_d", "changes", "T"):
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    for name in (
        "iterations",
        "converged",
        "termination",
        "replay_max_error",
        "u_max",
        "t_start",
        "t_end",
        "rhs_evals",
    ):
        assert getattr(back, name) == getattr(r, name)
    assert back.parameters == r.parameters and back.trajectory == r.trajectory
    # ... and rebuilt, deterministically, on the first evaluate.
    t = np.linspace(0.0, 3.0, 17)
    np.testing.assert_array_equal(back.evaluate(t).x, r.evaluate(t).x)
    np.testing.assert_array_equal(back.evaluate(t).u_d, r.evaluate(t).u_d)
    arrays = sum(a.nbytes for a in (r.t, r.y_d, r.dy_d, r.ddy_d, r.x, r.w, r.u_d, r.changes, r.T))
    assert len(data) < 1.1 * arrays  # psi and dpsi are views of x, not pickled again


def test_arrays_are_sampled_on_first_read_all_at_once():
    # stable_inverse() solves only; the first read of any array (or u_max) samples them all.
    r = stinv.stable_inverse(padding=1.0, replay=False)
    assert not {"t", "x", "u_d", "u_max"} & set(vars(r))
    u = r.u_d
    assert {"t", "y_d", "dy_d", "ddy_d", "x", "w", "u_d", "u_max"} <= set(vars(r))
    assert r.u_d is u  # kept, not sampled again
    # The samples are the dense solution's values, and on the default (check) grid u_max is
    # their maximum.
    np.testing.assert_array_equal(r.evaluate(r.t[::97]).u_d, r.u_d[::97])
    assert r.u_max == np.max(np.abs(r.u_d))
    # A result pickled before any read carries its arrays.
    fresh = stinv.stable_inverse(padding=1.0, replay=False)
    back = pickle.loads(pickle.dumps(fresh))
    assert back._handle is None
    np.testing.assert_array_equal(back.x, r.x)
    assert back.u_max == r.u_max
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        r.nope


def test_a_bad_dt_fails_the_call_not_a_later_read():
    # 3 s every 1e-7 s is 3e7 samples, beyond the grid limit: an OptionError of stable_inverse.
    with pytest.raises(stinv.OptionError) as e:
        stinv.stable_inverse(dt=1e-7, padding=1.0, replay=False)
    assert e.value.name == "dt" and e.value.value == 1e-7
    with pytest.raises(stinv.OptionError):
        stinv.stable_inverse(stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6]), dt=1e-8)


def test_concurrent_first_reads_sample_once():
    import threading

    r = stinv.stable_inverse(padding=1.0, replay=False)
    seen = []
    barrier = threading.Barrier(4)

    def read():
        barrier.wait()
        seen.append(r.x)

    threads = [threading.Thread(target=read) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(x is r.x for x in seen)  # one sampling, every thread sees its arrays


def test_non_default_inputs_survive_pickling():
    r = stinv.stable_inverse(
        stinv.Parameters(k3=9.0, variant="lagrangian"),
        stinv.SepticTrajectory(t0=0.5, tf=1.5, height=1.0),
        dt=0.01,
        padding=0.5,
        tol=1e-9,
    )
    back = pickle.loads(pickle.dumps(r))
    assert back.options["padding"] == 0.5 and back.options["tol"] == 1e-9
    np.testing.assert_array_equal(back.evaluate(r.t).x, r.x)


# -- progress and the GIL ----------------------------------------------------------------------


def test_progress_sees_decreasing_changes():
    seen = []
    r = stinv.stable_inverse(dt=0.01, progress=lambda i, change, evals: seen.append((i, change, evals)))
    assert [s[0] for s in seen] == list(range(1, r.iterations + 1))
    changes = [s[1] for s in seen]
    np.testing.assert_array_equal(changes, r.changes)
    assert all(b < a for a, b in zip(changes[1:-1], changes[2:]))  # decreasing after the first
    assert changes[-1] <= r.options["tol"] < changes[0]
    evals = [s[2] for s in seen]
    assert evals == sorted(evals) and evals[-1] == r.rhs_evals


def test_progress_exception_propagates():
    calls = []

    def progress(i, change, evals):
        calls.append(i)
        if i == 2:
            raise KeyError("stop here")

    with pytest.raises(KeyError, match="stop here"):
        stinv.stable_inverse(dt=0.01, progress=progress)
    assert calls == [1, 2]  # not called again after raising


def test_progress_must_be_callable():
    with pytest.raises(TypeError):
        stinv.stable_inverse(progress=42)


def test_gil_is_released_during_the_inversion():
    # A slow inversion (tight tolerances, a long window, no early stop) runs in a worker
    # thread while this thread keeps waking up; with the GIL held throughout it could not.
    # The assertion only needs a handful of wake-ups, so it is not timing-fragile.
    done = threading.Event()
    box = {}

    def work():
        t0 = time.perf_counter()
        try:
            box["result"] = stinv.stable_inverse(
                dt=0.05, rtol=1e-12, atol=1e-14, padding=3.0, tol=1e-300, max_iterations=25, accept_unconverged=True
            )
        except BaseException as e:  # reported below; never leave the waiting loop hanging
            box["error"] = e
        box["seconds"] = time.perf_counter() - t0
        done.set()

    worker = threading.Thread(target=work)
    wakeups = 0
    worker.start()
    while not done.is_set():
        time.sleep(0.001)
        wakeups += 1
    worker.join()
    assert "error" not in box, box.get("error")
    assert box["result"].iterations == 25
    if box["seconds"] < 0.05:
        pytest.skip(f"inversion too fast ({box['seconds']:.3f} s) to observe the GIL")
    assert wakeups >= 5, (wakeups, box["seconds"])


# -- errors ------------------------------------------------------------------------------------


def test_too_aggressive_trajectory_raises_convergence_error_promptly():
    t0 = time.perf_counter()
    with pytest.raises(stinv.ConvergenceError) as info:
        stinv.stable_inverse(trajectory=stinv.PaperTrajectory(t0=1.0, tf=1.05, height=200.0))
    assert time.perf_counter() - t0 < 5.0
    e = info.value
    assert isinstance(e, stinv.DivergenceError) and isinstance(e, RuntimeError)
    assert e.iteration >= 1 and e.reason and (math.isinf(e.change) or e.change > 0)


def test_iteration_cap():
    with pytest.raises(stinv.IterationCapError) as info:
        stinv.stable_inverse(max_iterations=2, dt=0.1)
    e = info.value
    assert isinstance(e, stinv.ConvergenceError)
    assert e.iteration == e.iterations == 2 and e.change > e.tol == 1e-8
    r = stinv.stable_inverse(max_iterations=2, accept_unconverged=True, dt=0.1)
    assert r.termination == "iteration_cap" and not r.converged


def test_non_hyperbolic_inverse_raises():
    with pytest.raises(stinv.HyperbolicityError) as info:
        stinv.stable_inverse(stinv.Parameters(b1=0.0))
    assert info.value.at == 0.0


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"method": "newton"}, "method"),
        ({"rtol": -1.0}, "rtol"),
        ({"atol": float("nan")}, "atol"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_iterations": 2.5}, "max_iterations"),
        ({"replay": "yes"}, "replay"),
        ({"window": [1.5, 3.0]}, "window"),
        ({"window": [0.0, 3.0, 4.0]}, "window"),
        ({"window": [0.0, float("inf")]}, "window"),
        ({"padding": -1.0}, "padding"),
        ({"dt": 0.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"frobnicate": 1}, "frobnicate"),
        ({"integrator": "rk4"}, "integrator"),
    ],
)
def test_bad_options_raise_option_error(kwargs, name):
    with pytest.raises(stinv.OptionError) as info:
        stinv.stable_inverse(**kwargs)
    assert isinstance(info.value, ValueError)
    assert info.value.name is not None and info.value.name.startswith(name)


def test_bad_inputs_raise_their_errors():
    with pytest.raises(stinv.ParameterError):
        stinv.stable_inverse({"M": -5.0})
    with pytest.raises(stinv.ParameterError):
        stinv.stable_inverse({"k9": 1.0})
    with pytest.raises(stinv.OptionError):
        stinv.stable_inverse({"variant": "quantum"})
    with pytest.raises(TypeError):
        stinv.stable_inverse(trajectory="paper")


def test_default_options():
    opts = stinv.default_options("paper")
    assert opts["method"] == "paper" and opts["window"] is None and opts["replay"] is True


@pytest.mark.parametrize("method, default", [("exact", "dop853"), ("paper", "rk45")])
def test_both_sweep_integrators_give_the_same_inverse(method, default):
    auto = stinv.stable_inverse(method=method, dt=0.01)
    assert auto.integrator == default and auto.options["integrator"] == "auto"
    other = "rk45" if default == "dop853" else "dop853"
    alt = stinv.stable_inverse(method=method, dt=0.01, integrator=other)
    assert alt.integrator == other
    # Two integrators on the same problem: the same u_d to the sweeps' accuracy.
    assert np.max(np.abs(alt.u_d - auto.u_d)) < 1e-7
    # The integrator survives pickling (the handle is rebuilt from the options).
    back = pickle.loads(pickle.dumps(alt))
    assert back.integrator == other
    assert abs(back.evaluate(1.5).u_d - alt.evaluate(1.5).u_d) < 1e-12


@pytest.mark.parametrize("height", [1e-250, 1e-150, 1e-20])
def test_tiny_moves_converge_scaled(height):
    """Tiny moves are the linear regime: u_d scales with the height (the 2 rad move's u_max is
    7.4387 N m), where 1e-250 used to be reported as diverging and 1e-150 to give a NaN."""
    r = stinv.stable_inverse(trajectory=stinv.PaperTrajectory(1.0, 2.0, height=height), dt=0.1, padding=1.0)
    assert r.converged
    assert abs(r.u_max / height - 7.4387456 / 2.0) < 1e-3 * 7.4387456 / 2.0
    assert r.replay_max_error < 1e-9 * height


def test_moves_below_1e_280_are_refused_naming_the_height():
    with pytest.raises(stinv.TrajectoryError, match="height") as e:
        stinv.stable_inverse(trajectory=stinv.PaperTrajectory(1.0, 2.0, height=1e-290))
    assert e.value.name == "height"
