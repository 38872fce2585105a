"""The TOML configuration shared with the CLI."""

import pytest
import stinv


def test_empty_config_is_the_paper_case():
    cfg = stinv.parse_config("")
    assert cfg.parameters == stinv.Parameters()
    assert cfg.trajectory == stinv.PaperTrajectory()
    assert cfg.solver == stinv.default_options()


def test_sections(tmp_path):
    text = """
variant = "lagrangian"

[parameters]
k3 = 9.5
I_l = 0.7

[trajectory]
kind = "septic"
t0 = 0.5
tf = 1.5
start = 0.25
height = 1.0

[solver]
method = "paper"
padding = 0.5
"""
    path = tmp_path / "case.toml"
    path.write_text(text)
    for cfg in (stinv.parse_config(text), stinv.load_config(path), stinv.load_config(str(path))):
        assert cfg.parameters == stinv.Parameters(k3=9.5, I_l=0.7, variant="lagrangian")
        assert cfg.trajectory == stinv.SepticTrajectory(t0=0.5, tf=1.5, start=0.25, height=1.0)
        assert isinstance(cfg.trajectory, stinv.SepticTrajectory)
        assert cfg.solver["method"] == "paper" and cfg.solver["padding"] == 0.5
        assert cfg.raw["parameters"]["k3"] == 9.5
    r = cfg.stable_inverse(dt=0.01)
    assert r.method == "paper" and (r.t_start, r.t_end) == (0.0, 2.0)
    r = stinv.stable_inverse(cfg.parameters, cfg.trajectory, dt=0.01, **{**cfg.solver, "method": "exact"})
    assert r.method == "exact" and r.converged


def test_unknown_key_names_it():
    with pytest.raises(stinv.ConfigError, match="k4"):
        stinv.parse_config("[parameters]\nk4 = 1.0\n")
    with pytest.raises(stinv.ConfigError, match="foo"):
        stinv.parse_config("[solver]\nfoo = 1\n")


def test_invalid_values_chain_the_specific_error():
    with pytest.raises(stinv.ConfigError) as info:
        stinv.parse_config("[parameters]\nM = -1.0\n")
    assert isinstance(info.value.__cause__, stinv.ParameterError)
    assert info.value.__cause__.name == "M"
    with pytest.raises(stinv.ConfigError) as info:
        stinv.parse_config("[trajectory]\nt0 = 3.0\n")
    assert isinstance(info.value.__cause__, stinv.TrajectoryError)
    with pytest.raises(stinv.ConfigError, match="rtol"):
        stinv.parse_config("[solver]\nrtol = -1.0\n")
    with pytest.raises(stinv.ConfigError):
        stinv.parse_config("[parameters\n")


def test_missing_file_names_the_path(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(stinv.ConfigError) as info:
        stinv.load_config(missing)
    assert info.value.path == str(missing) and str(missing) in str(info.value)
