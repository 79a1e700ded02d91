"""A ``[[beam]]`` along a joint (spr3pin.closedloop.beam_layout): the telescopic cantilever of
tests/closedloop/telescope.py against its closed forms at lengths the slider sets, the batched gravity against
Pinocchio's on the model laid out per configuration, polynomial terms with powers, and the files' errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spr3pin import cli
from spr3pin.closedloop import beam_layout, description, export, machine_path
from spr3pin.errors import InputError

from . import telescope as T

SLIDES = np.array([0.0, 0.35, -0.15, 0.8])


def configurations(m: description.Machine) -> np.ndarray:
    Q = np.zeros((len(SLIDES), m.model.nq))
    Q[:, m.model.idx_qs[m.model.getJointId("slide")]] = SLIDES
    return Q


@pytest.mark.parametrize("segments", [1, 3, 8])
def test_tip_sag_follows_the_length(tmp_path: Path, segments: int) -> None:
    """A tip force P along -z: sag P L^3 / (3 EI) (1 - 1 / (4 N^2)) with L = L0 + s at every slider value s
    (the hinges' lever arms laid out per configuration; the compliances (L / N) / EI the file's polynomials),
    to 1e-12 relative."""
    m = description.load(T.write(tmp_path / "t", segments))
    P = 150.0
    r = machine_path.deflect_path(m, qs=configurations(m), wrench=[0.0, 0.0, -P, 0.0, 0.0, 0.0], gravity=0.0)
    L = T.L0 + SLIDES
    want = -P * L**3 / (3.0 * T.EI) * (1.0 - 1.0 / (4.0 * segments**2))
    np.testing.assert_allclose(r.parts["external"][:, 2], want, rtol=1e-12, atol=0)
    # the tip's rotation about y: sum_k (h / EI) P (L - x_k), x_k = (k - 1/2) h (the midpoint hinges' exact sum: P L^2 / (2 EI))
    np.testing.assert_allclose(r.parts["external"][:, 4], P * L**2 / (2.0 * T.EI), rtol=1e-12, atol=0)


@pytest.mark.parametrize("segments", [2, 5])
def test_gravity_of_the_shares_is_the_beams_weight(tmp_path: Path, segments: int) -> None:
    """The bending joints' generalised gravity is -RHO g (L - x_k)^2 / 2 at every length (the shares placed per
    configuration), the batched gravity equals Pinocchio's on the model laid out at each configuration (1e-12),
    and the beam's self-weight sag is the sum over the hinges, sum_k (h / EI) RHO g (L - x_k)^3 / 2."""
    m = description.load(T.write(tmp_path / "t", segments))
    Q = configurations(m)
    kin = machine_path.kinematics(m, Q)
    bends = [m.v_index(f"bend{k}") for k in range(1, segments + 1)]
    r = machine_path.deflect_path(m, qs=Q)
    for i, q in enumerate(Q):
        L = T.L0 + SLIDES[i]
        h = L / segments
        x = (np.arange(1, segments + 1) - 0.5) * h
        np.testing.assert_allclose(kin.g[i, bends], -T.RHO * T.G * (L - x) ** 2 / 2.0, rtol=1e-12, atol=0)
        beam_layout.place(m.model, m.layouts, q)
        g = pin.computeGeneralizedGravity(m.model, m.model.createData(), q)
        np.testing.assert_allclose(kin.g[i], g, rtol=0, atol=1e-12 * np.abs(g).max())
        total = sum(m.model.inertias[j].mass for j in range(1, m.model.njoints))
        assert abs(total - T.RHO * L) < 1e-12 * T.RHO * L  # the line mass over [0, max(span, L)] = [0, L]
        sag = -np.sum(h / T.EI * T.RHO * T.G * (L - x) ** 3 / 2.0)
        assert abs(r.parts["gravity"][i, 2] - sag) < 1e-12 * abs(sag)


def test_a_span_beyond_the_beam_lands_on_the_root(tmp_path: Path) -> None:
    """A span longer than the beam: the line mass over [0, span] from the end, the part beyond the first hinge
    (and beyond the beam) on the root link, at the centre of [x_1, span] from the end; the hinges see only
    the beam's part."""
    keys = f'along = "slide"\noffset = {T.L0!r}\nend = "tipj"\ndirection = [1.0, 0.0, 0.0]\nmass = 12.0\nspan = 3.0\n'
    m = description.load(T.write(tmp_path / "t", 3, beam_keys=keys))
    lay = m.layouts[0]
    L = np.array([1.1, 1.5])
    mass, dist = beam_layout.shares(lay, L)
    np.testing.assert_allclose(mass.sum(axis=1), 12.0, rtol=1e-14)
    x1 = (3 - 0.5) * L / 3
    np.testing.assert_allclose(mass[:, 0], 4.0 * (3.0 - x1), rtol=1e-14)
    np.testing.assert_allclose(dist[:, 0], 0.5 * (x1 + 3.0), rtol=1e-14)


def test_polynomial_powers(tmp_path: Path) -> None:
    """``powers`` on a polynomial term (negative ones included): the compliance sum_n M_n s^n; a file without it
    reads as the powers 0, 1, ... (old files unchanged)."""
    from spr3pin.closedloop import machine_springs as ms

    extra = ('\n[[spring]]\nname = "x"\njoints = ["tipj"]\n[[spring.term]]\ngroup = "g"\nvariable = "slide"\n'
             f'offset = {T.L0!r}\npowers = [-2, 1]\ncoefficients = [[[2.0e-6]], [[3.0e-7]]]\n')
    d = T.write(tmp_path / "t", 2)
    text = (d / "telescope.springs.toml").read_text().replace('[[spring]]\nname = "tip"\njoints = ["tipj"]\nmatrix = [[0.0]]\n', "")
    (d / "telescope.springs.toml").write_text(text + extra)
    m = description.load(d)
    Q = configurations(m)
    J = np.zeros((len(Q), 6, m.model.nv))
    b = {x.spec.name: x for x in ms.evaluate(m, Q, J, {})}
    s = T.L0 + SLIDES
    np.testing.assert_allclose(b["x"].matrix[:, 0, 0], 2.0e-6 * s**-2 + 3.0e-7 * s, rtol=1e-14)
    np.testing.assert_allclose(b["bend1"].matrix[:, 0, 0], s / (2 * T.EI), rtol=1e-14)
    assert m.blocks[[x.name for x in m.blocks].index("bend1")].terms[0].powers == ()


def test_files_written_back_read_the_same(tmp_path: Path) -> None:
    """export writes the beam's keys and the powers back: the machine read again gives the same statics."""
    keys = f'along = "slide"\noffset = {T.L0!r}\nend = "tipj"\ndirection = [1.0, 0.0, 0.0]\nmass = {T.RHO!r}\nspan = 1.0\n'
    m = description.load(T.write(tmp_path / "t", 3, beam_keys=keys))
    export.write_machine(m, tmp_path / "out")
    m2 = description.load(tmp_path / "out")
    Q = configurations(m)
    a, b = (machine_path.deflect_path(x, qs=Q, wrench=[1.0, 2.0, -3.0, 0.0, 0.0, 0.0]) for x in (m, m2))
    for p in a.parts:
        np.testing.assert_allclose(b.parts[p], a.parts[p], rtol=1e-13, atol=1e-300)


L0 = repr(T.L0)
GOOD = f'along = "slide"\noffset = {L0}\nend = "tipj"\ndirection = [1.0, 0.0, 0.0]\n'
BAD = [  # (beam keys, extra beam keys, extra springs, words)
    (GOOD.replace('along = "slide"', 'along = "bend2"'), "", "", ["beam[0].along", "not prismatic"]),
    (GOOD, "length = 1.0\n", "", ["beam[0].length", "offset"]),
    (GOOD, "EI = 1.0\n", "", ["beam[0].EI", "[[spring]]"]),
    (GOOD.replace('end = "tipj"\n', ""), "", "", ["beam[0].end", "missing"]),
    (GOOD.replace('end = "tipj"', 'end = "nope"'), "", "", ["beam[0].end", "nope"]),
    (GOOD.replace(f"offset = {L0}", "offset = 2.0"), "", "", ["beam[0].bending", "midpoint chain"]),
    (GOOD.replace("direction = [1.0, 0.0, 0.0]", "direction = [0.0, 0.0, 1.0]"), "", "", ["beam[0]", "midpoint chain"]),
    (GOOD, "mass = 2.0\n", "", ["beam[0].span", "missing"]),
    (GOOD, "mass = -2.0\nspan = 1.0\n", "", ["beam[0].mass", ">= 0"]),
    ('length = 1.0\n', 'span = 1.0\n', "", ["beam[0].span", "along"]),
]


@pytest.mark.parametrize("keys, extra, springs, words", BAD, ids=[b[3][0] + ":" + b[3][1] for b in BAD])
def test_bad_beam_keys_are_one_line_naming_file_and_key(tmp_path: Path, keys: str, extra: str, springs: str, words: list[str]) -> None:
    d = T.write(tmp_path / "t", 3, beam_keys=keys, beam_extra=extra, springs_extra=springs)
    with pytest.raises(InputError) as e:
        description.load(d)
    msg = str(e.value)
    assert "\n" not in msg and "telescope.springs.toml" in msg and all(w in msg for w in words), msg


def test_chain_not_held_and_bad_powers(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="name_virtual"):
        description.load(T.write(tmp_path / "a", 3, virtual=False))
    d = T.write(tmp_path / "b", 2)
    p = d / "telescope.springs.toml"
    p.write_text(p.read_text().replace("coefficients = [[[0.0]]", "powers = [0]\ncoefficients = [[[0.0]]", 1))
    with pytest.raises(InputError, match=r"spring\[2\]\.term\[0\]\.powers.*2 integers"):
        description.load(d)
    p.write_text(p.read_text().replace("powers = [0]", "powers = [1, 1]", 1))
    with pytest.raises(InputError, match="distinct"):
        description.load(d)


def test_a_broken_beam_by_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``spr3pin deflect --robot DIR`` on a file with a bad beam key: one line on stderr, exit 2, nothing on stdout."""
    d = T.write(tmp_path / "t", 3, beam_extra="EI = 5.0\n")
    assert cli.main(["deflect", "--robot", str(d), "--pose", str(T.L0), "0", str(T.HEIGHT)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("spr3pin deflect: error: ") and "beam[0].EI" in err, err


def test_fe_frame_refuses_a_beam_along_a_joint(tmp_path: Path) -> None:
    from spr3pin.fe import machine as fe_machine

    m = description.load(T.write(tmp_path / "t", 2))
    with pytest.raises(InputError, match="follows a joint"):
        fe_machine.build(m, configurations(m)[0])


@given(segments=st.integers(1, 12), slide=st.floats(-0.6, 1.5), force=st.floats(1.0, 1e4))
@settings(max_examples=25, deadline=None)
def test_sag_follows_any_length_and_load(tmp_path_factory: pytest.TempPathFactory, segments: int, slide: float, force: float) -> None:
    """For any segment count, slider value and tip force: the midpoint chain's sag P L^3 / (3 EI) (1 - 1 / (4 N^2))
    with L = L0 + s (linear in P), the tool's compliance C_zz the same per unit force (1e-12)."""
    m = _telescope(tmp_path_factory, segments)
    Q = np.zeros((1, m.model.nq))
    Q[0, m.model.idx_qs[m.model.getJointId("slide")]] = slide
    r = machine_path.deflect_path(m, qs=Q, wrench=[0.0, 0.0, -force, 0.0, 0.0, 0.0], gravity=0.0)
    L = T.L0 + slide
    unit = L**3 / (3.0 * T.EI) * (1.0 - 1.0 / (4.0 * segments**2))
    assert abs(r.parts["external"][0, 2] + force * unit) <= 1e-12 * force * unit
    assert abs(r.compliance[0, 2, 2] - unit) <= 1e-12 * unit


_TELESCOPES: dict[int, description.Machine] = {}


def _telescope(factory: pytest.TempPathFactory, segments: int) -> description.Machine:
    """The telescope of ``segments`` segments, loaded once per test session (hypothesis draws many)."""
    if segments not in _TELESCOPES:
        _TELESCOPES[segments] = description.load(T.write(factory.mktemp("telescope"), segments))
    return _TELESCOPES[segments]
