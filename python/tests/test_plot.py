"""Figures (matplotlib is optional)."""

import sys

import pytest
import stinv


@pytest.fixture
def figure_module():
    pytest.importorskip("matplotlib")
    import stinv.plot

    return stinv.plot


def test_stable_inverse_figure(figure_module, paper_inverse, tmp_path):
    fig = figure_module.stable_inverse(paper_inverse)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels == ["output [rad]", "input [N m]", "displacement [m]", "angle [rad]"]
    assert fig.axes[-1].get_xlabel() == "time [s]"
    for ax in fig.axes:
        assert ax.get_legend() is not None and ax.lines
    fig.savefig(tmp_path / "inverse.png", dpi=50)
    assert (tmp_path / "inverse.png").stat().st_size > 1000


def test_state_selection(figure_module, paper_inverse):
    fig = figure_module.stable_inverse(paper_inverse, states=("theta_rp", "dtheta_rp", "dx_p"), title="x")
    assert [ax.get_ylabel() for ax in fig.axes][2:] == ["angle [rad]", "angular velocity [rad/s]", "velocity [m/s]"]
    with pytest.raises(KeyError):
        figure_module.stable_inverse(paper_inverse, states=("theta_x",))


def test_zero_dynamics_figure(figure_module):
    fig = figure_module.zero_dynamics(stinv.zero_dynamics())
    assert len(fig.axes) == 1 and fig.axes[0].get_xlabel() == "Re [1/s]"


def test_clear_message_without_matplotlib(monkeypatch, paper_inverse):
    import stinv.plot

    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # makes `import matplotlib` fail
    with pytest.raises(ImportError, match=r"pip install stinv\[plot\]"):
        stinv.plot.stable_inverse(paper_inverse)


def test_wrong_types_are_type_errors_naming_the_argument():
    import stinv.plot

    r = stinv.stable_inverse(dt=0.05)
    with pytest.raises(TypeError, match="result must be"):
        stinv.plot.stable_inverse("not a result")
    with pytest.raises(TypeError, match="states must be"):
        stinv.plot.stable_inverse(r, states="x_p")
    with pytest.raises(TypeError, match="states must hold str"):
        stinv.plot.stable_inverse(r, states=[1, 2])
    with pytest.raises(TypeError, match="fig must be"):
        stinv.plot.stable_inverse(r, fig=42)
    with pytest.raises(TypeError, match="title must be"):
        stinv.plot.stable_inverse(r, title=3)
    with pytest.raises(TypeError, match="sim must be"):
        stinv.plot.tracking(r)
    with pytest.raises(TypeError, match="zd must be"):
        stinv.plot.zero_dynamics(None)


def test_linear_inverses_are_drawn():
    import stinv.plot

    traj = stinv.SepticTrajectory(1.0, 2.0, start=0.0, height=1.0)
    g = stinv.LinearSystem.from_tf([-1, 1], [1, 6, 11, 6])
    fig = stinv.plot.stable_inverse(stinv.stable_inverse(g, traj, dt=0.01))
    assert [ax.get_ylabel() for ax in fig.axes] == ["output", "input", "desired state"]
    d = stinv.LinearSystem.from_tf([1, -1.5, 0.44], [1, -1.4, 0.63, -0.09], dt=0.02)
    fig = stinv.plot.stable_inverse(stinv.stable_inverse(d, traj))
    assert len(fig.axes) == 3
