"""The cart-pole derived with sympy.physics.mechanics, inverted and tracked by stinv.

The equations come from a ``LagrangesMethod`` (cart of mass m_c on a rail pushed by F, a point
mass m_p on a massless rod of length l, the angle theta from upright); stinv prints them into
its expression language, compiles them once in Rust, and inverts the cart's septic move of
0.5 m over [1, 2.5] s:

* the zero dynamics are the inverted pendulum, theta'' = (g/l) sin(theta): +-sqrt(g/l);
* the stable inverse swings the pole *before* the move (the unstable zero) and settles it
  after; it agrees with the built-in cart-pole to rounding;
* the closed loop (stable-inversion feedforward plus LQR feedback) tracks to ~1e-7 m, beside
  the LQR feedback alone; with a 20 % heavier pole in the plant (model mismatch) the feedback
  takes up the difference.

Run:  python examples/cartpole_sympy.py [--out-dir DIR]   (needs sympy and matplotlib)
"""

from __future__ import annotations

import argparse
import pathlib

import numpy as np

import stinv

try:
    import sympy as sp
    from sympy.physics.mechanics import LagrangesMethod, Lagrangian, Particle, Point, ReferenceFrame, dynamicsymbols
except ImportError:  # pragma: no cover - the example needs sympy
    raise SystemExit("this example needs sympy: pip install sympy")


def cart_pole() -> stinv.MechanicalSystem:
    """The cart-pole's Lagrange equations, as a stinv system."""
    x, theta = dynamicsymbols("x theta")
    F = sp.Symbol("F")
    m_c, m_p, l, g = sp.symbols("m_c m_p l g", positive=True)
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    cart_point = O.locatenew("C", x * N.x)
    cart_point.set_vel(N, x.diff() * N.x)
    bob_point = cart_point.locatenew("P", l * sp.sin(theta) * N.x + l * sp.cos(theta) * N.y)
    bob_point.set_vel(N, bob_point.pos_from(O).dt(N))
    cart, bob = Particle("cart", cart_point, m_c), Particle("bob", bob_point, m_p)
    bob.potential_energy = m_p * g * l * sp.cos(theta)
    lm = LagrangesMethod(Lagrangian(N, cart, bob), [x, theta], forcelist=[(cart_point, F * N.x)], frame=N)
    lm.form_lagranges_equations()
    return stinv.MechanicalSystem.from_sympy(
        lm, input=F, output=x, parameters={m_c: 1.0, m_p: 0.1, l: 0.5, g: 9.81}
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=pathlib.Path, default=pathlib.Path("."))
    args = parser.parse_args()

    system = cart_pole()
    print(system)
    print("mass matrix entries as compiled:", system.spec["mass"])
    zd = stinv.zero_dynamics(system)
    print(f"zero dynamics: {zd.eigenvalues} (sqrt(g/l) = {np.sqrt(9.81 / 0.5):.6f})")

    move = stinv.SepticTrajectory(1.0, 2.5, start=0.0, height=0.5)
    inv = stinv.stable_inverse(system, move)
    built_in = stinv.stable_inverse({"kind": "cart-pole"}, move)
    times = np.linspace(inv.t_start, inv.t_end, 2001)
    gap = np.max(np.abs(inv.evaluate(times).u_d - built_in.evaluate(times).u_d))
    print(f"inverse: {inv}")
    print(f"max |u_d - u_d(built-in cart-pole)| = {gap:.1e}")
    # The same inverse by piecewise Chebyshev collocation (method="spectral"): a fraction of the
    # sweeps' work for a nonlinearity this mild.
    spectral = stinv.stable_inverse(system, move, method="spectral")
    gap_s = np.max(np.abs(spectral.evaluate(inv.t).u_d - inv.u_d))
    print(f"spectral method: {spectral.rhs_evals} evaluations (sweeps: {inv.rhs_evals}), max |u_d - u_d(exact)| = {gap_s:.1e}")
    theta = inv.x[:, 1]
    print(f"the pole leans up to {np.degrees(np.abs(theta[inv.t < 1.0])).max():.2f} deg before the move starts")

    tracking = stinv.simulate(system, trajectory=move)
    feedback = stinv.simulate(system, controller="pd", trajectory=move)
    mismatch = stinv.simulate(system, trajectory=move, plant={"m_p": 0.12})
    for name, sim in (("stable inversion + LQR", tracking), ("LQR alone", feedback), ("m_p 20 % off", mismatch)):
        print(f"{name:24s} max |y - y_d| = {sim.max_abs_error:.2e} m, max |u| = {sim.u_max:.3f} N")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    axes[0].plot(inv.t, inv.y_d, label="$y_d$ (cart)")
    axes[0].plot(feedback.t, feedback.y, "--", label="LQR alone")
    axes[0].plot(tracking.t, tracking.y, ":", label="stable inversion + LQR")
    axes[0].set_ylabel("cart [m]")
    axes[1].plot(inv.t, np.degrees(inv.x[:, 1]), color="C2", label=r"$\theta_d$")
    axes[1].set_ylabel("pole [deg]")
    axes[2].plot(inv.t, inv.u_d, color="C1", label="$u_d$")
    axes[2].set_ylabel("force [N]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.axvspan(1.0, 2.5, color="0.9")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    fig.suptitle("Cart-pole from sympy.physics.mechanics: stable inverse and closed loop")
    args.out_dir.mkdir(parents=True, exist_ok=True)
    path = args.out_dir / "cartpole_sympy.png"
    fig.savefig(path, dpi=100)
    print(f"figure: {path}")


if __name__ == "__main__":
    main()
