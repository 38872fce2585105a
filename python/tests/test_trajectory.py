"""Desired output trajectories."""

import math
import pickle
import warnings

import numpy as np
import pytest
import stinv


def test_paper_formula():
    tr = stinv.PaperTrajectory()
    t = np.linspace(1.0, 2.0, 11)
    want = 2 * (t - 1) - np.sin(2 * np.pi * (t - 1)) / np.pi
    np.testing.assert_allclose(tr(t), want, atol=1e-14)
    assert tr(0.3) == 0.0 and tr(2.5) == 2.0


def test_scalar_and_array_shapes():
    tr = stinv.SepticTrajectory(t0=0.0, tf=1.0, height=1.0)
    jet = tr.evaluate(0.25)
    assert all(isinstance(v, float) for v in jet)
    assert jet._fields == ("y", "dy", "ddy", "dddy")
    grid = np.linspace(-1, 2, 12).reshape(3, 4)
    jet = tr.evaluate(grid)
    assert all(v.shape == (3, 4) for v in jet)
    assert tr.evaluate([]).y.shape == (0,)
    np.testing.assert_array_equal(tr.evaluate(grid).y, tr(grid))


@pytest.mark.parametrize("cls", [stinv.PaperTrajectory, stinv.SepticTrajectory])
def test_derivatives_match_finite_differences(cls):
    tr = cls(t0=0.5, tf=1.7, height=1.4)
    t = np.linspace(0.55, 1.65, 23)
    h = 1e-5
    jp, jm, j = tr.evaluate(t + h), tr.evaluate(t - h), tr.evaluate(t)
    for k in range(3):
        fd = (jp[k] - jm[k]) / (2 * h)
        np.testing.assert_allclose(fd, j[k + 1], rtol=1e-5, atol=1e-5)


def test_septic_is_c3_at_the_ends():
    tr = stinv.SepticTrajectory(t0=0.0, tf=1.0, start=0.5, height=1.0)
    for t in (1e-9, 1 - 1e-9):
        assert all(abs(v) < 1e-6 for v in tr.evaluate(t)[1:])
    assert tr(-5.0) == 0.5 and tr(5.0) == tr.y_end == 1.5


def test_infinite_times_are_the_rest_values():
    tr = stinv.PaperTrajectory()
    np.testing.assert_array_equal(tr([-np.inf, np.inf]), [0.0, 2.0])


def test_nan_time_raises():
    with pytest.raises(stinv.TrajectoryError):
        stinv.PaperTrajectory().evaluate([0.0, float("nan")])


@pytest.mark.parametrize(
    "make",
    [
        lambda: stinv.PaperTrajectory(t0=2.0, tf=1.0),
        lambda: stinv.PaperTrajectory(t0=1.0, tf=1.0),
        lambda: stinv.SepticTrajectory(t0=0.0, tf=-1.0),
        lambda: stinv.PaperTrajectory(height=float("nan")),
        lambda: stinv.SepticTrajectory(start=float("inf")),
        lambda: stinv.Trajectory("cubic"),
    ],
)
def test_invalid_trajectories_raise(make):
    with pytest.raises(stinv.TrajectoryError) as info:
        make()
    assert isinstance(info.value, ValueError)


def test_empty_transition_names_tf():
    with pytest.raises(stinv.TrajectoryError) as info:
        stinv.PaperTrajectory(t0=2.0, tf=1.0)
    assert info.value.name == "tf" and info.value.value == 1.0


def test_value_semantics_and_pickle():
    a = stinv.SepticTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0)
    assert a == stinv.Trajectory("septic", 0.0, 2.0, 1.0, -1.0)
    assert a != stinv.PaperTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0)
    assert hash(a) == hash(stinv.SepticTrajectory(t0=0.0, tf=2.0, start=1.0, height=-1.0))
    for tr in (a, stinv.PaperTrajectory(height=0.5)):
        back = pickle.loads(pickle.dumps(tr))
        assert back == tr and type(back) is type(tr) and repr(back) == repr(tr)
    assert repr(stinv.PaperTrajectory()) == "PaperTrajectory(t0=1.0, tf=2.0, height=2.0)"
    with pytest.raises(AttributeError):
        a.t0 = 3.0
    assert math.isclose(a.duration, 2.0)


# -- one argument order: start and height by keyword in PaperTrajectory and SepticTrajectory --


def _paper_by_hand(t, t0, tf, start, height):
    s = min(max((t - t0) / (tf - t0), 0.0), 1.0)
    return start + height * (s - math.sin(2 * math.pi * s) / (2 * math.pi))


def _septic_by_hand(t, t0, tf, start, height):
    s = min(max((t - t0) / (tf - t0), 0.0), 1.0)
    return start + height * (35 * s**4 - 84 * s**5 + 70 * s**6 - 20 * s**7)


@pytest.mark.parametrize("cls, by_hand", [(stinv.PaperTrajectory, _paper_by_hand), (stinv.SepticTrajectory, _septic_by_hand)])
def test_start_and_height_by_keyword_mean_the_same_in_both(cls, by_hand):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the keyword form never warns
        tr = cls(0.5, 2.0, start=0.3, height=-1.25)
    assert (tr.t0, tr.tf, tr.start, tr.height) == (0.5, 2.0, 0.3, -1.25)
    for t in (0.0, 0.5, 0.8, 1.25, 1.9, 2.0, 3.0):
        assert tr(t) == pytest.approx(by_hand(t, 0.5, 2.0, 0.3, -1.25), abs=1e-14)


def test_the_former_positional_orders_warn_and_keep_their_meaning():
    # PaperTrajectory took (t0, tf, height, start); SepticTrajectory (t0, tf, start, height).
    with pytest.warns(DeprecationWarning, match="PaperTrajectory.*by keyword"):
        paper = stinv.PaperTrajectory(1.0, 2.0, 1.5)
    assert (paper.start, paper.height) == (0.0, 1.5)
    with pytest.warns(DeprecationWarning, match="PaperTrajectory"):
        paper = stinv.PaperTrajectory(1.0, 2.0, 1.5, 0.25)
    assert (paper.start, paper.height) == (0.25, 1.5)
    assert paper(3.0) == pytest.approx(1.75)
    with pytest.warns(DeprecationWarning, match="SepticTrajectory.*by keyword"):
        septic = stinv.SepticTrajectory(1.0, 2.0, 0.25, 1.5)
    assert (septic.start, septic.height) == (0.25, 1.5)
    assert septic(1.5) == pytest.approx(_septic_by_hand(1.5, 1.0, 2.0, 0.25, 1.5), abs=1e-14)
    with pytest.warns(DeprecationWarning):
        assert stinv.PaperTrajectory(1.0, 2.0, 1.5, start=0.25) == stinv.PaperTrajectory(1.0, 2.0, start=0.25, height=1.5)


def test_a_value_given_twice_or_too_many_arguments_is_a_type_error():
    with pytest.raises(TypeError, match="multiple values for argument 'height'"):
        stinv.PaperTrajectory(1.0, 2.0, 1.5, height=1.0)
    with pytest.raises(TypeError, match="multiple values for argument 'start'"):
        stinv.SepticTrajectory(1.0, 2.0, 0.5, start=1.0)
    with pytest.raises(TypeError, match="at most 4 positional"):
        stinv.SepticTrajectory(1.0, 2.0, 0.0, 1.0, 3.0)


def test_defaults_are_unchanged():
    for cls in (stinv.PaperTrajectory, stinv.SepticTrajectory):
        tr = cls()
        assert (tr.t0, tr.tf, tr.start, tr.height) == (1.0, 2.0, 0.0, 2.0)
