"""The exception hierarchy: one class per core error kind, each reached by a bad input."""

import pickle
import subprocess
import sys

import pytest
import stinv
from stinv import _core

HIERARCHY = {
    "StinvError": (Exception,),
    "ParameterError": (stinv.StinvError, ValueError),
    "TrajectoryError": (stinv.StinvError, ValueError),
    "OptionError": (stinv.StinvError, ValueError),
    "ConfigError": (stinv.StinvError, ValueError),
    "HyperbolicityError": (stinv.StinvError,),
    "ConvergenceError": (stinv.StinvError, RuntimeError),
    "DivergenceError": (stinv.ConvergenceError,),
    "IterationCapError": (stinv.ConvergenceError,),
    "IntegrationError": (stinv.StinvError, RuntimeError),
}


@pytest.mark.parametrize("name, bases", HIERARCHY.items())
def test_hierarchy(name, bases):
    cls = getattr(stinv, name)
    assert cls is getattr(stinv.errors, name)
    assert not hasattr(_core, name)  # declared in Python; the extension only raises them
    assert cls.__bases__ == bases
    assert cls.__module__ == "stinv" and cls.__name__ == name
    assert cls.__doc__


def test_hyperbolicity_error_is_not_a_value_error():
    assert not issubclass(stinv.HyperbolicityError, ValueError)
    assert not issubclass(stinv.ConvergenceError, ValueError)


# Each class raised by a bad input that reaches it.
CASES = [
    (stinv.ParameterError, lambda: stinv.Parameters(m=-1.0)),
    (stinv.ParameterError, lambda: stinv.Parameters(k2=float("nan"))),
    (stinv.ParameterError, lambda: stinv.Parameters(q=1.0)),
    (stinv.OptionError, lambda: stinv.Parameters(variant="exact")),
    (stinv.OptionError, lambda: stinv.stable_inverse(method="printed")),
    (stinv.TrajectoryError, lambda: stinv.PaperTrajectory(t0=1.0, tf=0.5)),
    (stinv.ConfigError, lambda: stinv.parse_config("variant = 3")),
    (stinv.HyperbolicityError, lambda: stinv.zero_dynamics({"b1": 0.0})),
    (stinv.DivergenceError, lambda: stinv.stable_inverse(trajectory=stinv.PaperTrajectory(t0=1, tf=1.05, height=200))),
    (stinv.IterationCapError, lambda: stinv.stable_inverse(max_iterations=1, dt=0.1)),
    # The plant's open-loop replay at tolerances the integrator cannot meet.
    (stinv.IntegrationError, lambda: stinv.stable_inverse(dt=0.1, max_steps=20)),
]


@pytest.mark.parametrize("cls, make", CASES, ids=[f"{c.__name__}-{i}" for i, (c, _) in enumerate(CASES)])
def test_each_class_is_reached(cls, make):
    with pytest.raises(cls) as info:
        make()
    assert type(info.value) is cls
    assert str(info.value)


@pytest.mark.parametrize("cls, make", CASES[:4] + CASES[8:10], ids=lambda v: getattr(v, "__name__", ""))
def test_errors_pickle_with_their_attributes(cls, make):
    with pytest.raises(cls) as info:
        make()
    e = info.value
    back = pickle.loads(pickle.dumps(e))
    assert type(back) is cls and str(back) == str(e)
    for attr in ("name", "value", "iteration", "iterations", "change", "tol", "reason"):
        if hasattr(e, attr):
            a, b = getattr(e, attr), getattr(back, attr)
            assert a == b or (a != a and b != b)  # NaN == NaN here


def test_attributes_default_to_none():
    e = stinv.ConvergenceError("x")
    assert e.iteration is None and e.change is None
    assert stinv.ParameterError("x").name is None


def test_catch_all_with_the_base_class():
    for _, make in CASES:
        with pytest.raises(stinv.StinvError):
            make()


def test_nothing_crashes_the_interpreter():
    # Every bad input of the cases above, in a fresh interpreter: it must exit normally.
    code = "\n".join(
        [
            "import stinv",
            "bad = [",
            "  lambda: stinv.Parameters(m=-1.0), lambda: stinv.Parameters(k1=float('nan')),",
            "  lambda: stinv.Parameters(zz=1), lambda: stinv.Parameters(variant='x'),",
            "  lambda: stinv.PaperTrajectory(t0=2, tf=1), lambda: stinv.PaperTrajectory().evaluate(float('nan')),",
            "  lambda: stinv.zero_dynamics({'b1': 0.0}), lambda: stinv.zero_dynamics(at=float('nan')),",
            "  lambda: stinv.stable_inverse(method='x'), lambda: stinv.stable_inverse(rtol=float('nan')),",
            "  lambda: stinv.stable_inverse(trajectory=stinv.PaperTrajectory(t0=1, tf=1.05, height=200)),",
            "  lambda: stinv.stable_inverse(trajectory=stinv.PaperTrajectory(t0=1, tf=1 + 1e-12)),",
            "  lambda: stinv.stable_inverse({'k1': 1e308}), lambda: stinv.stable_inverse({'I_p': 1e-300}),",
            "  lambda: stinv.stable_inverse(window=[-1e6, 1e6]), lambda: stinv.stable_inverse(max_steps=1),",
            "  lambda: stinv.stable_inverse(dt=0.1).evaluate(float('nan')), lambda: stinv.load_config('/nonexistent.toml'),",
            "]",
            "for f in bad:",
            "    try:",
            "        f()",
            "    except stinv.StinvError:",
            "        pass",
            "    else:",
            "        raise SystemExit('no error from ' + repr(f))",
            "print('ok')",
        ]
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
    assert "panicked" not in out.stderr


def test_tolerances_below_double_precision_are_refused_with_the_reason():
    with pytest.raises(stinv.OptionError) as info:
        stinv.stable_inverse(rtol=1e-30)
    message = str(info.value)
    assert "rtol = 1e-30" in message and "double precision" in message


def test_numpy_integers_are_integers():
    import numpy as np

    r = stinv.stable_inverse(max_iterations=np.int64(60), padding=1.0)
    assert r.converged


def test_strings_are_not_sequences_of_numbers_and_none_is_not_a_path():
    with pytest.raises(TypeError, match="x0"):
        stinv.simulate(x0="0000000000")
    with pytest.raises(TypeError, match="out_dir"):
        stinv.reproduce(None)


def test_python_m_stinv_exits_as_the_cli():
    # python -m stinv reproduces the paper: the same exit statuses as `stinv reproduce`.
    from stinv.__main__ import _exit_status, main

    assert _exit_status(stinv.HyperbolicityError("x")) == 3
    assert _exit_status(stinv.DivergenceError("x")) == 4
    assert _exit_status(stinv.IterationCapError("x")) == 4
    assert _exit_status(stinv.IntegrationError("x")) == 5
    assert _exit_status(stinv.ParameterError("x")) == 2
    assert _exit_status(OSError("x")) == 2
    assert main(["--out-dir", "/dev/null/cannot", "--no-figures"]) == 2  # an I/O failure
