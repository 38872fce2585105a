"""stable_inverse(nonlinear, trajectory, preview=T): the receding horizon of the Rust core,
against the decay e^(-sigma T) of the cart-pole's linearised zero dynamics (sigma = sqrt(g/l))
and against the exact inverse for a preview that covers the whole move."""

import numpy as np
import pytest

import stinv

CART_POLE = {"kind": "cart-pole", "parameters": {"m_c": 1.0, "m_p": 0.1, "l": 0.5, "g": 9.81}}


def test_the_cart_pole_error_decays_like_e_to_the_minus_sigma_t():
    traj = stinv.SepticTrajectory(t0=1.0, tf=2.0, height=0.5)
    sigma = np.sqrt(9.81 / 0.5)
    p1, p2 = (stinv.stable_inverse(CART_POLE, traj, preview=T, block=0.05) for T in (0.5, 1.0))
    assert isinstance(p1, stinv.PreviewedInverse) and p1.preview == 0.5 and p1.block == 0.05
    assert p1.t.shape == p1.u_d.shape == p1.u_exact.shape == p1.y_d.shape and p1.inversions > 0
    # 5 % of e^(-sigma 0.5): the rod's nonlinearity moves the ratio by second-order terms only
    # (0.05 % measured); 5 % pins sigma to +-0.1 1/s.
    assert abs(p2.max_error / p1.max_error / np.exp(-sigma * 0.5) - 1.0) < 0.05
    # A preview of 4 s covers the move from every block that moves: the error is the solver's.
    long = stinv.stable_inverse(CART_POLE, traj, preview=4.0, block=0.1)
    assert long.max_error < 1e-5 * np.abs(long.u_exact).max()


def test_bad_previews_and_blocks_raise_naming_them():
    traj = stinv.SepticTrajectory(t0=1.0, tf=2.0, height=0.5)
    with pytest.raises(stinv.ParameterError) as e:
        stinv.stable_inverse(CART_POLE, traj, preview=-1.0)
    assert e.value.name == "preview"
    with pytest.raises(stinv.ParameterError) as e:
        stinv.stable_inverse(CART_POLE, traj, preview=0.5, block=1.0)  # longer than the preview
    assert e.value.name == "block"
    with pytest.raises(stinv.ParameterError) as e:
        stinv.stable_inverse(CART_POLE, traj, preview=0.5, block="x")
    assert e.value.name == "block"
    with pytest.raises(stinv.OptionError) as e:
        stinv.stable_inverse(CART_POLE, traj, block=0.1)  # no preview
    assert e.value.name == "block"


def test_the_stable_part_carried_and_recomputed_agree_to_what_the_preview_costs():
    # The stable part carried from block to block saw the previous block's horizon, one block
    # shorter: the inputs differ from the recomputed ones by far less than the preview's own
    # error, and on a preview covering the move both equal the exact inverse.
    traj = stinv.SepticTrajectory(t0=1.0, tf=2.0, height=0.5)
    carried = stinv.stable_inverse(CART_POLE, traj, preview=0.5, block=0.05)
    recomputed = stinv.stable_inverse(CART_POLE, traj, preview=0.5, block=0.05, past="recomputed")
    gap = np.abs(carried.u_d - recomputed.u_d).max()
    assert 0.0 < gap < 0.1 * recomputed.max_error
    with pytest.raises(stinv.ParameterError) as e:
        stinv.stable_inverse(CART_POLE, traj, preview=0.5, past="forgotten")
    assert e.value.name == "past"
    with pytest.raises(stinv.OptionError) as e:
        stinv.stable_inverse(CART_POLE, traj, past="carried")  # no preview
    assert e.value.name == "past"
