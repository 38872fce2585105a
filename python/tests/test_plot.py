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
