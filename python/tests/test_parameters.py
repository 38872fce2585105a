"""Parameters: Table 1 defaults, overrides, validation, value semantics."""

import copy
import math
import pickle

import pytest
import stinv

TABLE_1 = {
    "M": 5.0,
    "m": 0.5,
    "r": 0.3,
    "I_l": 0.6,
    "I_r": 0.05,
    "I_p": 5.0,
    "k1": 2600.0,
    "k2": 2960.0,
    "k3": 8.0,
    "b1": 14.0,
    "b2": 15.0,
    "b3": 0.04,
    "b4": 0.007,
}


def test_defaults_are_table_1():
    p = stinv.Parameters()
    assert p.to_dict() == TABLE_1
    assert list(p.to_dict()) == list(stinv.PARAMETER_NAMES) == list(TABLE_1)
    assert p.variant == "printed"
    for name, value in TABLE_1.items():
        assert getattr(p, name) == value and p[name] == value
    assert repr(p) == "Parameters()"


def test_overrides_and_repr():
    p = stinv.Parameters(k3=9.5, I_l=0.7, variant="lagrangian")
    assert p.k3 == 9.5 and p.I_l == 0.7 and p.k1 == 2600.0
    assert p.overrides == {"I_l": 0.7, "k3": 9.5}
    assert repr(p) == "Parameters(I_l=0.7, k3=9.5, variant='lagrangian')"
    assert eval(repr(p), {"Parameters": stinv.Parameters}) == p
    # Integers are accepted as floats.
    assert stinv.Parameters(k1=2500).k1 == 2500.0


def test_equality_hash_and_immutability():
    a = stinv.Parameters(b3=0.05)
    assert a == stinv.Parameters(b3=0.05)
    assert a != stinv.Parameters(b3=0.05, variant="lagrangian")
    assert a != stinv.Parameters()
    assert len({a, stinv.Parameters(b3=0.05), stinv.Parameters()}) == 2
    with pytest.raises(AttributeError):
        a.k1 = 1.0
    with pytest.raises(AttributeError):
        a.nope  # noqa: B018
    assert a.replace(k1=1.0).k1 == 1.0 and a.k1 == 2600.0
    assert copy.deepcopy(a) == a


def test_dict_round_trip():
    p = stinv.Parameters(k2=3000.0, variant="lagrangian")
    assert stinv.Parameters.from_dict(p.to_dict(), variant=p.variant) == p
    assert stinv.Parameters.from_dict({**p.to_dict(), "variant": "lagrangian"}) == p
    assert stinv.Parameters.from_dict({}) == stinv.Parameters()


@pytest.mark.parametrize("protocol", range(pickle.HIGHEST_PROTOCOL + 1))
def test_pickle(protocol):
    p = stinv.Parameters(k3=7.0, variant="lagrangian")
    back = pickle.loads(pickle.dumps(p, protocol=protocol))
    assert back == p and back.variant == "lagrangian" and type(back) is stinv.Parameters


@pytest.mark.parametrize(
    "overrides, name",
    [
        ({"m": -0.5}, "m"),
        ({"M": 0.0}, "M"),
        ({"k1": -1.0}, "k1"),
        ({"b4": -1e-9}, "b4"),
        ({"k1": float("nan")}, "k1"),
        ({"I_p": float("inf")}, "I_p"),
        ({"M": 0.4}, "M"),  # M must exceed m
    ],
)
def test_invalid_values_name_the_parameter(overrides, name):
    with pytest.raises(stinv.ParameterError) as info:
        stinv.Parameters(**overrides)
    e = info.value
    assert isinstance(e, ValueError) and isinstance(e, stinv.StinvError)
    assert e.name == name and name in str(e)
    value = overrides[name]
    assert (math.isnan(e.value) and math.isnan(value)) or e.value == value


def test_not_positive_definite():
    # M I_l = 3 <= (m r)^2 = 16.
    with pytest.raises(stinv.ParameterError, match="positive definite"):
        stinv.Parameters(m=4.0, r=1.0)


def test_unknown_name():
    with pytest.raises(stinv.ParameterError) as info:
        stinv.Parameters(k4=1.0)
    assert info.value.name == "k4" and "k4" in str(info.value)
    with pytest.raises(stinv.ParameterError):
        stinv.Parameters.from_dict({"Ip": 5.0})


def test_unknown_variant():
    with pytest.raises(stinv.OptionError) as info:
        stinv.Parameters(variant="hamiltonian")
    assert info.value.name == "variant" and info.value.value == "hamiltonian"


@pytest.mark.parametrize("value", ["5", None, [1.0], True])
def test_wrong_types(value):
    with pytest.raises(TypeError):
        stinv.Parameters(M=value)


def test_units_and_table():
    assert stinv.Parameters.units("I_l") == "kg m^2"
    assert len(stinv.Parameters().table().splitlines()) == 13
