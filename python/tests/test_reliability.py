"""Bad input from Python: each case of the adversarial sweep (issue 27) that was accepted, merged
silently or reported misleadingly is an error naming the cause."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
import tomllib

import stinv

sp = pytest.importorskip("sympy")

CART_POLE = {"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81}


def cart_pole(output="x", forces=None, **params):
    return stinv.MechanicalSystem(
        q=["x", "theta"],
        dq=["dx", "dtheta"],
        mass=[["m_c + m_p", "m_p*l*cos(theta)"], ["m_p*l*cos(theta)", "m_p*l**2"]],
        forces=forces or ["-m_p*l*sin(theta)*dtheta**2", "-m_p*g*l*sin(theta)"],
        input=[1, 0],
        output=output,
        parameters={**CART_POLE, **params},
    )


# -- silent wrong results -------------------------------------------------------------------


def test_an_output_linear_at_rest_only_and_a_kink_in_a_force_are_refused():
    # x for x < 10, 3 x - 20 above: a move to 20 gave y != y_d; sign(theta) a "converged"
    # inverse with a residual of 7e-3.
    with pytest.raises(stinv.ParameterError) as e:
        cart_pole(output="x + (abs(x - 10) + (x - 10))")
    assert (e.value.name, e.value.symbol, e.value.position) == ("output", "abs", 5)
    with pytest.raises(stinv.ParameterError) as e:
        cart_pole(forces=["0", "-m_p*g*l*sin(theta) + 0.01*sign(theta)"])
    assert (e.value.name, e.value.symbol) == ("forces[1]", "sign")
    assert "smooth" in str(e.value)
    theta = sp.Symbol("theta")
    with pytest.raises(stinv.ParameterError) as e:
        cart_pole(forces=["0", -sp.Symbol("m_p") * sp.Symbol("g") * sp.Symbol("l") * sp.sin(theta) + sp.Abs(theta)])
    assert (e.value.name, e.value.symbol) == ("forces[1]", "Abs")


def test_sympy_symbols_that_print_alike_are_refused_naming_both():
    m1, m2 = sp.Symbol("m c"), sp.Symbol("m_c")
    x = sp.Symbol("x")
    with pytest.raises(stinv.ParameterError) as e:
        stinv.MechanicalSystem([x], ["dx"], [[m1 + m2]], [x], [1], x, {m1: 1.0, m2: 2.0})
    assert "'m c'" in str(e.value) and "'m_c'" in str(e.value) and e.value.name == "m_c"
    # Only among the parameters, too.
    with pytest.raises(stinv.ParameterError):
        stinv.MechanicalSystem(["x"], ["dx"], [[1]], ["x"], [1], "x", {m1: 1.0, m2: 2.0})
    # Two symbols of the expressions.
    with pytest.raises(stinv.ParameterError) as e:
        stinv.MechanicalSystem([x], ["dx"], [[1]], [sp.Symbol("x ") + sp.Symbol("x_")], [1], x, {"x_": 1.0})
    assert "'x '" in str(e.value) and "'x_'" in str(e.value)


def test_sympy_pi_is_pi_even_beside_a_parameter_named_pi():
    # sympy.pi printed as the name "pi" took the parameter's value.
    x = sp.Symbol("x")
    s = stinv.MechanicalSystem([x], ["dx"], [[1]], [sp.pi * x + sp.Symbol("pi")], [1], x, {"pi": 5.0})
    # x'' = u - (pi x + 5): at x = 1, u = 0 the acceleration is -(pi + 5).
    assert s.rhs([1.0, 0.0], 0.0)[1] == pytest.approx(-(np.pi + 5.0), rel=1e-15)


# -- accepted although invalid ----------------------------------------------------------------


def test_parameters_named_like_a_coordinate_or_a_rate_are_refused():
    for name in ("x", "dtheta"):
        with pytest.raises(stinv.ParameterError) as e:
            cart_pole(**{name: 3.0})
        assert f"'{name}' = 3" in str(e.value)


def test_a_string_is_not_a_time():
    tr = stinv.SepticTrajectory()
    for bad in ("1.5", ["1.5"], np.array(["1.5"])):
        with pytest.raises(TypeError, match="real number"):
            tr.evaluate(bad)
    assert tr.evaluate(np.int64(3)).y == 2.0


def test_loose_tolerances_and_window_with_padding_are_option_errors():
    for kw, name in (
        ({"rtol": 0.99}, "rtol"),
        ({"rtol": 10.0}, "rtol"),
        ({"atol": 1e-300}, "atol"),
        ({"atol": 1e6}, "atol"),
        ({"window": [0.0, 3.0], "padding": 1.0}, "padding"),
    ):
        with pytest.raises(stinv.OptionError) as e:
            stinv.stable_inverse(**kw)
        assert e.value.name == name, kw


# -- files ----------------------------------------------------------------------------------


def test_to_toml_escapes_newlines_and_carriage_returns():
    s = cart_pole(forces=["-m_p*l*sin(theta)*dtheta**2\n", "-m_p*g*l*\r\nsin(theta)\t"])
    text = s.to_toml()
    system = tomllib.loads(text)["system"]
    assert system["forces"] == ["-m_p*l*sin(theta)*dtheta**2\n", "-m_p*g*l*\r\nsin(theta)\t"]
    back = stinv.parse_config(text)
    assert back is not None


# -- misleading errors ----------------------------------------------------------------------


def test_trajectory_fields_are_named():
    with pytest.raises(TypeError, match="t0"):
        stinv.SepticTrajectory(t0=None)
    with pytest.raises(TypeError, match="height"):
        stinv.PaperTrajectory(height=object())
    with pytest.raises(stinv.TrajectoryError) as e:
        stinv.PolynomialTrajectory(smoothness=-1)
    assert (e.value.name, e.value.value) == ("smoothness", -1)
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(stinv.TrajectoryError) as e:
        stinv.Trajectory.from_samples(t, t, degree=-3)
    assert (e.value.name, e.value.value) == ("degree", -3)
    with pytest.raises(stinv.TrajectoryError) as e:
        stinv.Trajectory.from_samples(np.stack([t, t]), np.stack([t, t]))
    assert e.value.name == "times" and "shape (2, 11)" in str(e.value)
    with pytest.raises(stinv.TrajectoryError) as e:
        stinv.Trajectory.from_samples(t, t[:, None])
    assert e.value.name == "values"


def test_a_bad_sample_sets_the_index():
    t = np.linspace(0.0, 1.0, 11)
    y = t.copy()
    y[4] = np.nan
    with pytest.raises(stinv.TrajectoryError) as e:
        stinv.Trajectory.from_samples(t, y)
    assert (e.value.name, e.value.index) == ("values", 4)
    t2 = t.copy()
    t2[6] = t2[5]
    with pytest.raises(stinv.TrajectoryError) as e:
        stinv.Trajectory.from_samples(t2, t)
    assert e.value.index == 6


def test_an_entry_not_finite_at_rest_is_named():
    with pytest.raises(stinv.ParameterError) as e:
        cart_pole(forces=["1/x", "-m_p*g*l*sin(theta)"])
    assert e.value.name == "forces[0]" and e.value.value == np.inf and "at rest" in str(e.value)


def test_discrete_config_overrides_that_do_not_apply_are_named():
    cfg = stinv.parse_config(
        '[system]\nkind = "linear"\nnum = [1.0, -1.5, 0.44]\nden = [1.0, -1.4, 0.63, -0.09]\ndt = 0.02\n'
        '[trajectory]\nkind = "septic"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n'
    )
    for kw, name in (({"dt": 0.5}, "dt"), ({"rtol": 1e-3}, "rtol"), ({"dt": 0.5, "rtol": 1e-3}, None)):
        with pytest.raises(stinv.OptionError) as e:
            cfg.stable_inverse(**kw)
        assert name is None or e.value.name == name, (kw, e.value)
    r = cfg.stable_inverse(tail_tol=1e-10)
    assert r.dt == 0.02


def test_a_capped_window_carries_its_note():
    # The CLI printed the note; Python's result had none.
    r = stinv.stable_inverse(max_padding=0.5)
    assert r.window_note is not None and "max_padding = 0.5" in r.window_note
    assert (r.t_start, r.t_end) == (0.5, 2.5)
    assert stinv.stable_inverse(padding=1.0).window_note is None
    assert r.note == r.window_note


def test_a_fast_zero_is_solved_by_the_exponential_convolution_and_stiff_sweeps_say_so():
    # (s - 1e4) / ((s+1)(s+2)(s+3)): the explicit sweeps ran at their stability limit and gave
    # u_d 41 % of its peak off without a word. The truth: u = (1 / (s - a)) w, w = den(s) y_d,
    # for the septic move of 1 over [1, 2]; at t = 1.5, where the jumps of y_d^(4) at 1 and 2
    # are 5000 time constants away, the series u = -(1/a) sum_k w^(k) / a^k is exact.
    a = 1e4
    g = stinv.LinearSystem.from_tf([1.0, -a], [1.0, 6.0, 11.0, 6.0])
    traj = stinv.SepticTrajectory(t0=1.0, tf=2.0, height=1.0)
    r = stinv.stable_inverse(g, traj)
    assert r.method == "modal" and r.note is None  # the linear default since session 14
    s = np.polynomial.Polynomial([0, 0, 0, 0, 35, -84, 70, -20])  # y_d in s = t - 1
    w = s.deriv(3) + 6 * s.deriv(2) + 11 * s.deriv(1) + 6 * s
    truth = -sum(w.deriv(k)(0.5) / a**k for k in range(8)) / a
    # To 1e-8 of the peak (0.00727), by the default and by the collocation.
    assert abs(float(r.evaluate(1.5).u_d) - truth) < 1e-8 * r.u_max
    spectral = stinv.stable_inverse(g, traj, method="spectral")
    assert abs(float(spectral.evaluate(1.5).u_d) - truth) < 1e-8 * spectral.u_max
    sweeps = stinv.stable_inverse(g, traj, method="exact")
    assert sweeps.method == "exact" and "stiff" in sweeps.note


def discrete_system():
    return stinv.LinearSystem.from_tf([1.0, -1.5, 0.44], [1.0, -1.4, 0.63, -0.09], dt=0.02)


def test_a_discrete_inverse_pickles_and_a_negative_tail_cap_is_an_option_error():
    import pickle

    g = discrete_system()
    r = stinv.stable_inverse(g, stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0), tail_tol=1e-10)
    back = pickle.loads(pickle.dumps(r))
    assert np.array_equal(back.k, r.k) and np.array_equal(back.u_d, r.u_d)
    assert back.inputs_at(np.array([r.k[-1] + 5]))[0] == r.inputs_at(np.array([r.k[-1] + 5]))[0]
    for bad in (-1, 2.5, True):
        with pytest.raises(stinv.OptionError) as e:
            stinv.stable_inverse(g, stinv.SepticTrajectory(), max_tail_samples=bad)
        assert e.value.name == "max_tail_samples"


def test_plot_labels_come_from_the_plant():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import stinv.plot

    sim = stinv.simulate({"kind": "cart-pole"}, trajectory=stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5), t_end=3.0)
    fig = stinv.plot.tracking(sim)
    assert [ax.get_ylabel() for ax in fig.axes] == ["output [m]", "error [m]", "input [N]"]
    assert "theta" not in fig.axes[0].get_legend().get_texts()[0].get_text()


def _interrupt_after_cpu(seconds):
    """Raise KeyboardInterrupt (as Ctrl-C does) once this process has used ``seconds`` of CPU
    time from now: the run's own progress, not the wall clock."""
    import signal

    if not hasattr(signal, "setitimer"):
        pytest.skip("no interval timers on this platform")

    def interrupt(signum, frame):
        signal.default_int_handler(signal.SIGINT, frame)

    previous = signal.signal(signal.SIGVTALRM, interrupt)
    signal.setitimer(signal.ITIMER_VIRTUAL, seconds)

    def restore():
        signal.setitimer(signal.ITIMER_VIRTUAL, 0.0)
        signal.signal(signal.SIGVTALRM, previous)

    return restore


def test_ctrl_c_stops_sampling_millions_of_points():
    # 3e6 samples of the paper's inverse take seconds; Ctrl-C was ignored until the end.
    # The interrupt must stop the sampling, not surface after it: the interrupted read uses
    # less than half the CPU time of a full one (CPU time of this process, not the wall clock).
    import time

    r = stinv.stable_inverse(padding=1.0, dt=1e-6)  # checked now, sampled on first read
    start = time.process_time()
    restore = _interrupt_after_cpu(0.05)
    try:
        with pytest.raises(KeyboardInterrupt):
            _ = r.u_d
    finally:
        restore()
    interrupted = time.process_time() - start
    start = time.process_time()
    assert r.u_d.shape == (3_000_001,)  # a later read samples afresh
    full = time.process_time() - start
    assert interrupted < 0.5 * full, (interrupted, full)


def test_simulate_arguments_are_option_errors_naming_them():
    for kw, name in (({"dt": 0.0}, "dt"), ({"rtol": -1.0}, "rtol"), ({"t_start": 2.0, "t_end": 1.0}, "t_end")):
        with pytest.raises(stinv.OptionError) as e:
            stinv.simulate(**kw)
        assert e.value.name == name, kw


@pytest.mark.parametrize("solver", ["", "[solver]\ntail_tol = 1e-3\n", "[solver]\ntail_tol = 1e-9\nmax_padding = 0.5\n"])
def test_a_discrete_config_gives_the_cli_inverse(tmp_path, solver):
    # Python's Config ignored [solver] tail_tol (and used 1e-12 where the CLI used 1e-6): the
    # same file gave two output ranges. Both now read [solver] the same way.
    from test_simulate import _cli

    cli = _cli()
    if cli is None:
        pytest.skip("the stinv binary is not built")
    text = (
        '[system]\nkind = "linear"\nnum = [1.0, -1.5, 0.44]\nden = [1.0, -1.4, 0.63, -0.09]\ndt = 0.02\n'
        '[trajectory]\nkind = "septic"\nt0 = 1.0\ntf = 2.0\nheight = 1.0\n' + solver
    )
    path = tmp_path / "d.toml"
    path.write_text(text)
    out = tmp_path / "u.csv"
    subprocess.run([str(cli), "invert", "--config", str(path), "--quiet", "--out", str(out)], check=True, capture_output=True)
    header = out.read_text().splitlines()[0].split(",")
    cols = (header.index("k"), header.index("u_d"))
    rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2, usecols=cols)
    r = stinv.parse_config(text).stable_inverse()
    assert len(r.u_d) == len(rows), (len(r.u_d), len(rows))
    assert np.array_equal(r.k, rows[:, 0])
    assert np.allclose(r.u_d, rows[:, 1], rtol=1e-12, atol=1e-15)


def test_a_dt_too_fine_is_refused_before_the_solve():
    # It was checked only when the result was made, after seconds of solving: the progress
    # callback shows whether an iteration ran.
    calls = []
    with pytest.raises(stinv.OptionError) as e:
        stinv.stable_inverse(dt=1e-9, progress=lambda *a: calls.append(a))
    assert e.value.name == "dt" and calls == []


def test_a_sampled_reference_is_fitted_once():
    # Each evaluate (and each inversion) converted the samples and fitted the spline again:
    # evaluating a 5e6-sample reference in a loop did not finish in a minute.
    t = np.linspace(1.0, 2.0, 20_001)
    traj = stinv.Trajectory.from_samples(t, 0.5 * (1 - np.cos(np.pi * (t - 1))))
    before = stinv._core.spline_fits()
    for x in np.linspace(0.5, 2.5, 50):
        traj.evaluate(x)
    stinv.stable_inverse(stinv.LinearSystem.from_tf([-1.0, 1.0], [1.0, 6.0, 11.0, 6.0]), traj, dt=0.01)
    assert stinv._core.spline_fits() == before
    assert abs(float(traj(1.5)) - 0.5) < 1e-9
    assert traj.times.nbytes == 8 * len(t) and not traj.values.flags.writeable


def test_ctrl_c_stops_fitting_millions_of_samples():
    # Fitting (or smoothing) 5e6 samples took seconds with Ctrl-C ignored until the end. The
    # interrupt (raised after 50 ms of this process's CPU time) must stop the fit: the
    # interrupted fit uses less than half the CPU time of a full one.
    import time

    t = np.linspace(0.0, 1.0, 2_000_001)
    y = 0.5 * (1 - np.cos(np.pi * t))
    for smoothing in (None, 10.0):
        start = time.process_time()
        restore = _interrupt_after_cpu(0.05)
        try:
            with pytest.raises(KeyboardInterrupt):
                stinv.Trajectory.from_samples(t, y, smoothing=smoothing)
        finally:
            restore()
        interrupted = time.process_time() - start
        start = time.process_time()
        traj = stinv.Trajectory.from_samples(t, y, smoothing=smoothing)
        full = time.process_time() - start
        assert interrupted < 0.5 * full, (smoothing, interrupted, full)
        assert abs(float(traj(0.5)) - 0.5) < 1e-6
