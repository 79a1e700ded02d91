import math
import re
from pathlib import Path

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


# ---------------------------------------------------------------- messages and boundaries (issue 13)

def _sj(m3):
    """Three S-joint matrices: the paper's first two and ``m3``."""
    p = P.paper_params().compliance.s_joint
    return (p[0], p[1], tuple(tuple(float(x) for x in row) for row in m3))


@pytest.mark.parametrize("text, message", [
    ("[mass]\nm_P = [1.0, 2.0]\n", "parameter mass.m_P must be a number, got (1.0, 2.0)"),
    ("[mass]\nm_P = 'x'\n", "parameter mass.m_P must be a number, got 'x'"),
    ("[mass]\nm_P = true\n", "parameter mass.m_P must be a number, got True"),
    ("[mass]\nr_G0 = 0.1\n", "parameter mass.r_G0 must be a list of 3 numbers, got 0.1"),
    ("[mass]\nr_G0 = [0.1, 0.2]\n", "parameter mass.r_G0 must be a list of 3 numbers, got (0.1, 0.2)"),
    ("[mass]\nr_G0 = [0.1, 0.2, [0.3]]\n", "parameter mass.r_G0 must be a list of 3 numbers, got (0.1, 0.2, (0.3,))"),
    ("[compliance]\ns_joint = 1e-9\n", "parameter compliance.s_joint must be three 3x3 matrices (a list of 3 lists of 3 lists of 3 numbers), got 1e-09"),
    ("[mass]\nm_P = 1e13\n", "parameter mass.m_P = 1e+13 is out of range: |value| must be 0 or within [1e-30, 1e+12] (SI units)"),
    ("[mass]\nm_P = -1.0\n", "parameter mass.m_P must be > 0, got -1.0"),
    ("[compliance]\nc_nut = -1e-9\n", "parameter compliance.c_nut must be >= 0, got -1e-09"),
    ("[mass]\nm_P = nan\n", "parameter mass.m_P must be finite, got nan"),
    ("[readings]\nrho2_sign = 'plus'\n", "parameter readings.rho2_sign must be one of minus, printed; got 'plus'"),
    ("[geometry]\nd = 0.477\n", "geometry.d (0.477) must be smaller than geometry.e (0.477)"),
    ("[compliance]\nc_y4y4_lbody_min = 8e-9\n", "compliance.c_y4y4_lbody_min (8e-09) exceeds compliance.c_y4y4_lbody_max (7.592e-09)"),
    ("[compliance]\nc_y4z4_lbody_min = 1e-8\nc_y4z4_lbody_max = 1e-8\n",
     "compliance matrix compliance limb body (y4, z4) at q_min is not positive semi-definite"),
    ("mass = 1.0\n", "parameter section [mass] must be a table"),
    ("[masses]\n", "unknown parameter section [masses] (known: geometry, workspace, compliance, mass, readings, inertia)"),
    ("[workspace]\nQ = 1.0\n", "unknown parameter workspace.Q (known: H, R, h, f)"),
])
def test_the_message_names_the_field_and_the_rule(text, message):
    with pytest.raises(ParameterError) as e:
        P.loads(text, partial=True)
    assert str(e.value).startswith(message), str(e.value)


def test_loads_is_complete_by_default_and_names_the_missing_section():
    with pytest.raises(ParameterError, match=r"^missing parameter section \[geometry\]$"):
        P.loads("[mass]\nm_P = 1.0\n")
    with pytest.raises(ParameterError, match="^parameters must be a table of sections$"):
        P.from_dict([1, 2])


def test_magnitude_bounds_are_inclusive_and_zero_is_allowed():
    lo, hi = P.MAGNITUDE
    assert P.loads(f"[mass]\nm_P = {hi!r}\n", partial=True).mass.m_P == hi
    assert P.loads(f"[compliance]\nc_nut = {lo!r}\n", partial=True).compliance.c_nut == lo
    assert P.loads("[compliance]\nc_nut = 0.0\n", partial=True).compliance.c_nut == 0.0  # a rigid nut
    for bad in (hi * 1.0000001, lo * 0.9999999):
        with pytest.raises(ParameterError, match="out of range"):
            P.loads(f"[compliance]\nc_nut = {bad!r}\n", partial=True)


def test_psd_check_accepts_singular_and_rigid_and_refuses_small_negative_eigenvalues(params):
    assert params.replace(compliance__s_joint=_sj(np.zeros((3, 3)))).compliance.s_joint[2][0][0] == 0.0
    assert params.replace(compliance__s_joint=_sj(np.diag([1e-9, 1e-9, 0.0]))).compliance.s_joint[2][2][2] == 0.0
    with pytest.raises(ParameterError, match=r"compliance.s_joint\[3\] is not positive semi-definite"):
        params.replace(compliance__s_joint=_sj(np.diag([1e-9, 1e-9, -1e-20])))  # -1e-11 relative < -1e-12
    m = np.diag([1e-9, 1e-9, 1e-9])
    m[0, 1], m[1, 0] = 1e-10, 1e-10 * (1 + 1e-6)  # asymmetric by 1e-6 relative: refused (rtol 1e-9)
    with pytest.raises(ParameterError, match=r"compliance matrix compliance.s_joint\[3\] is not symmetric"):
        params.replace(compliance__s_joint=_sj(m))
    m[1, 0] = 1e-10 * (1 + 1e-12)  # round-off: accepted
    params.replace(compliance__s_joint=_sj(m))


def test_replace_splits_at_the_first_double_underscore(params):
    with pytest.raises(ParameterError, match=r"^unknown parameter mass\.m__P$"):
        params.replace(mass__m__P=1.0)
    with pytest.raises(ParameterError, match=r"^replace\(\) takes section__field keys, got 'm_P'$"):
        params.replace(m_P=1.0)
    with pytest.raises(ParameterError, match=r"^unknown parameter section 'masses'$"):
        params.replace(masses__m_P=1.0)


def test_short_repr_cuts_long_values_at_80_characters():
    assert P._short("x" * 78) == repr("x" * 78)  # 80 characters with the quotes: kept
    long = P._short("x" * 79)
    assert len(long) == 80 and long.endswith(" ...)") and long.startswith("'xxx")


def test_toml_writes_strings_booleans_and_refuses_other_values():
    assert P._toml_value('a"b\\c') == 'a"b\\c' and P._toml_value(True) is True and P._toml_value(False) is False
    assert P._toml_value(2) == 2.0 and type(P._toml_value(2)) is float and P._toml_value((1, (2.5,))) == [1.0, [2.5]]
    assert P.loads(P.dumps(P.paper_params())) == P.paper_params()
    text = P.dumps(P.paper_params())
    assert text.startswith("# spr3pin parameter set (SI units). Generated by spr3pin.spr3.params.dumps.\n# Units per section:\n")
    assert "\n#   [mass]: kg, m, m/s^2\n" in text and "\n\n[geometry]\n" in text
    with pytest.raises(ParameterError, match=r"^cannot write \{1: 2\} to TOML$"):
        P._toml_value({1: 2})


def test_load_refuses_folders_large_files_and_other_encodings(tmp_path):
    with pytest.raises(ParameterError, match=rf"^cannot read parameter file {re.escape(str(tmp_path))}: not a regular file$"):
        P.load(tmp_path)
    with pytest.raises(ParameterError, match=r": no such file$"):
        P.load(tmp_path / "missing.toml")
    f = tmp_path / "big.toml"
    f.write_bytes(b"#" * P.MAX_FILE_SIZE)  # exactly the limit: read (a comment is valid TOML)
    assert P.load(f) == P.paper_params()
    f.write_bytes(b"#" * (P.MAX_FILE_SIZE + 1))
    with pytest.raises(ParameterError, match=r"is larger than 1 MiB$"):
        P.load(f)
    f.write_bytes("[mass]\n# caf\xe9\n".encode("latin-1"))
    with pytest.raises(ParameterError, match=r"is not UTF-8 text \(byte 12: b'\\xe9'\)$"):
        P.load(f)


@pytest.mark.parametrize("text, message", [
    ("[mass]\nr_G0 = [nan, 0.0, 0.0]\n", "parameter mass.r_G0 must be finite, got nan"),  # every entry is checked
    ("[geometry]\ngamma = [-1e13, 0.0, 3.0]\n", "parameter geometry.gamma = -1e+13 is out of range"),
    ("[compliance]\ns_joint = [" + ", ".join(["[[1e-9, 0.0, 0.0], [0.0, 1e-9, 0.0], [0.0, 0.0, 1e-9]]"] * 2
                                             + ["[[1e-9, 0.0, 0.0], [0.0, 1e-9, 0.0], [0.0, 0.0, nan]]"]) + "]\n",
     "parameter compliance.s_joint must be finite, got nan"),  # the last entry of the last matrix
])
def test_every_entry_of_a_vector_or_matrix_is_checked(text, message):
    with pytest.raises(ParameterError) as e:
        P.loads(text, partial=True)
    assert str(e.value).startswith(message), str(e.value)


def test_an_unreadable_file_is_one_error():
    path = Path("/proc/self/mem")  # a regular file whose read fails (EIO)
    if not path.is_file():
        pytest.skip("no /proc")
    with pytest.raises(ParameterError, match=r"^cannot read parameter file /proc/self/mem: Input/output error$"):
        P.load(path)
