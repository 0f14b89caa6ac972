import pickle

import pytest

import posture


def test_presets_and_defaults():
    assert posture.Body.presets() == ["li2012", "winter", "mihelj2003"]
    b = posture.Body()
    assert b == posture.Body("li2012") == posture.Body.preset("li2012")
    assert b.name == "li2012"
    assert b.height == pytest.approx(1.76)
    assert b.gravity == pytest.approx(9.81)
    assert b.total_mass == pytest.approx(76.0)
    assert set(b.leg) == {"mass", "length", "com", "inertia"}
    assert b.leg["inertia"] == pytest.approx(0.45)
    assert b.trunk["inertia"] == pytest.approx(0.35)
    assert set(b.foot) == {"mass", "ankle_height", "com_x", "heel_x", "toe_x"}
    assert set(b.limits) == {"theta1_min", "theta1_max", "theta2_min", "theta2_max"}
    assert b.foot["heel_x"] < 0 < b.foot["toe_x"]
    assert 0 < b.cop_equilibrium < b.foot["toe_x"]
    for name in posture.Body.presets():
        assert posture.Body.preset(name).name == name
    m = posture.Body("mihelj2003")
    assert m.total_mass == pytest.approx(64.0)
    assert m.height == pytest.approx(1.74)


def test_units():
    b = posture.Body()
    u = b.units
    assert u["beta_s"] == pytest.approx((b.height / b.gravity) ** 0.5)
    assert u["length_m"] == b.height
    assert u["torque_nm"] == pytest.approx(b.total_mass * b.gravity * b.height)


def test_toml_round_trip_and_overrides():
    b = posture.Body("winter")
    assert posture.Body.from_toml(b.to_toml()) == b
    c = posture.Body.from_toml('preset = "winter"\nheight = 1.80\n[trunk]\nmass = 55.0\n')
    assert c.height == pytest.approx(1.80)
    assert c.trunk["mass"] == pytest.approx(55.0)
    assert c.leg == b.leg
    assert c.name == "winter (modified)"
    d = b.to_dict()
    assert d["name"] == "winter" and d["trunk"] == b.trunk and d["height"] == b.height


def test_pickle():
    b = posture.Body.from_toml("height = 1.9")
    assert pickle.loads(pickle.dumps(b)) == b


def test_errors():
    with pytest.raises(ValueError, match="unknown body preset `nobody`"):
        posture.Body("nobody")
    with pytest.raises(ValueError, match="unknown body preset"):
        posture.Body.preset("x")
    with pytest.raises(ValueError, match="cannot parse body TOML"):
        posture.Body.from_toml("height = = 1")
    with pytest.raises(ValueError, match="cannot parse body TOML"):
        posture.Body.from_toml("wings = 2")
    with pytest.raises(ValueError, match="invalid trunk.mass = -1"):
        posture.Body.from_toml("[trunk]\nmass = -1.0")
    with pytest.raises(ValueError, match="invalid height"):
        posture.Body.from_toml("height = 0.5")
    with pytest.raises(TypeError):
        posture.linearize(body=3)


def test_a_subjects_body_from_height_and_mass():
    b = posture.Body.from_height_mass(1.8, 80.0)
    assert b.height == pytest.approx(1.8)
    assert b.total_mass == pytest.approx(80.0)
    assert b.name.startswith("winter-scaled")
    # Winter's fractions, scaled: the same body as the winter preset at its own size.
    w = posture.Body("winter")
    same = posture.Body.from_height_mass(w.height, w.total_mass)
    assert same.leg["length"] == pytest.approx(w.leg["length"])
    assert same.trunk["mass"] == pytest.approx(w.trunk["mass"])
    with pytest.raises(ValueError, match="height"):
        posture.Body.from_height_mass(3.5, 70.0)
    with pytest.raises(ValueError, match="mass"):
        posture.Body.from_height_mass(1.7, -2.0)


def test_a_subjects_body_agrees_with_the_cli(cli):
    j = cli("linearize", "--height", "1.8", "--mass", "80", "--json")
    assert posture.Body.from_height_mass(1.8, 80.0).to_dict() == j["body"]
