import math

import numpy as np
import pytest

from spr3pin.errors import ParameterError
from spr3pin.spr3 import params as P


def test_defaults_are_the_paper_in_si(params):
    assert params.geometry.a1 == 0.240 and params.geometry.b2 == 0.550
    assert math.isclose(params.geometry.phi, math.radians(12))
    assert params.workspace.H == 1.3 and params.workspace.R == 0.75
    assert math.isclose(params.compliance.s_joint[0][0][0], 3.045e-9)
    assert math.isclose(params.compliance.s_joint[2][0][2], 0.0738e-9)
    assert math.isclose(params.compliance.c_x5a5_rjoint, 2.816e-8)
    assert math.isclose(params.compliance.c_y4y4_pjoint, 62e-9)
    assert params.mass.m_P == 144.5 and params.mass.m_L == 174.0
    assert params.readings.rho2_sign == "minus"


def test_toml_round_trip(params, tmp_path):
    f = tmp_path / "p.toml"
    P.save(params, f)
    back = P.load(f, partial=False)
    assert back == params
    assert P.loads(P.dumps(params), partial=False) == params


def test_partial_file_keeps_paper_values(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[mass]\nm_P = 100.0\n[readings]\nself_weight = 'point'\n")
    p = P.load(f)
    assert p.mass.m_P == 100.0 and p.readings.self_weight == "point"
    assert p.geometry == P.Geometry()


@pytest.mark.parametrize(
    "text, field",
    [
        ("[mass]\nm_P = -1.0\n", "mass.m_P"),
        ("[mass]\nm_P = nan\n", "mass.m_P"),
        ("[mass]\nm_Q = 1.0\n", "mass.m_Q"),
        ("[masses]\nm_P = 1.0\n", "[masses]"),
        ("[compliance]\nc_motor = -1e-3\n", "compliance.c_motor"),
        ("[compliance]\nc_motor = 'big'\n", "compliance.c_motor"),
        ("[readings]\nrho2_sign = 'plus'\n", "readings.rho2_sign"),
        ("[geometry]\nd = 0.0\n", "geometry.d"),
    ],
)
def test_bad_values_name_the_field(text, field):
    with pytest.raises(ParameterError, match=field.replace("[", r"\[").replace("]", r"\]")):
        P.loads(text, partial=True)


def test_missing_key_is_an_error_when_not_partial(params):
    d = P.to_dict(params)
    del d["mass"]["m_L"]
    with pytest.raises(ParameterError, match="missing parameter mass.m_L"):
        P.from_dict(d)


def test_non_spd_compliance_is_rejected(params):
    sj = np.array(params.compliance.s_joint)
    sj[0, 0, 1] = sj[0, 1, 0] = 10e-9  # |c_xy| > sqrt(c_xx c_yy): indefinite
    with pytest.raises(ParameterError, match="s_joint\\[1\\].*positive semi-definite"):
        params.replace(compliance__s_joint=tuple(map(tuple, map(lambda m: tuple(map(tuple, m)), sj))))
    sj = np.array(params.compliance.s_joint)
    sj[1, 0, 1] += 1e-10  # asymmetric
    with pytest.raises(ParameterError, match="not symmetric"):
        params.replace(compliance__s_joint=tuple(tuple(map(tuple, m)) for m in sj))


def test_bad_file_and_bad_toml(tmp_path):
    with pytest.raises(ParameterError, match="cannot read parameter file"):
        P.load(tmp_path / "nope.toml")
    f = tmp_path / "bad.toml"
    f.write_text("[mass\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        P.load(f)


def test_replace_rejects_unknown(params):
    with pytest.raises(ParameterError, match="unknown parameter mass.zz"):
        params.replace(mass__zz=1.0)
    assert params.replace(mass__m_P=1.0).mass.m_P == 1.0
