"""A telescopic cantilever from files: a slider ``slide`` along x (its value s) carries the arm, a beam of N
segments (``[[beam]]`` along ``slide``, length L = L0 + s) clamped at the base's origin and laid out again at
every configuration, its end at the arm's frame (the rigid joint ``tipj``, the tool frame ``tool`` after it);
each segment's bending joint about y a compliance (L / N) / EI, a polynomial in the slider's value; the beam's
mass a line density RHO over its length (``span`` 1 m, so max(span, L) = L for L > 1 m).

Closed forms (midpoint hinges at x_k = (k - 1/2) L / N from the clamp): a tip force P along -z sags the tip by
P L^3 / (3 EI) (1 - 1 / (4 N^2)); the weight of the beam beyond hinge k loads it with the moment
RHO g (L - x_k)^2 / 2 (each share of the mass a uniform piece at its centre), so the generalised gravity of
bending joint k is -RHO g (L - x_k)^2 / 2 (a rotation about +y lowers the points along +x)."""

from __future__ import annotations

from pathlib import Path

L0, HEIGHT, EI, RHO, G = 1.2, 0.5, 2.0e4, 3.0, 9.81


def write(folder: Path, segments: int = 4, *, springs_extra: str = "", beam_extra: str = "", beam_keys: str | None = None,
          virtual: bool = True) -> Path:
    """The files in ``folder``; ``beam_keys`` replaces the beam's keys, ``beam_extra``/``springs_extra`` are added
    to the beam table / the springs file (bad-input tests); ``virtual``: the chain's joints held by the kinematics."""
    N = segments
    h0 = L0 / N
    folder.mkdir(parents=True, exist_ok=True)
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    joints = [f'<joint name="slide" type="prismatic"><parent link="base"/><child link="arm"/><origin xyz="{L0!r} 0 {HEIGHT!r}"/>'
              f'<axis xyz="1 0 0"/>{limit}</joint>']
    links = ['<link name="base"/>', '<link name="arm"/>']
    parent = "arm"
    for k in range(1, N + 1):
        x = -(N - 0.5) * h0 if k == 1 else h0
        joints.append(f'<joint name="bend{k}" type="revolute"><parent link="{parent}"/><child link="piece{k}"/>'
                      f'<origin xyz="{x!r} 0 0"/><axis xyz="0 1 0"/>{limit}</joint>')
        links.append(f'<link name="piece{k}"/>')
        parent = f"piece{k}"
    joints.append(f'<joint name="tipj" type="prismatic"><parent link="{parent}"/><child link="tip"/><origin xyz="{0.5 * h0!r} 0 0"/>'
                  f'<axis xyz="1 0 0"/>{limit}</joint>')
    joints.append('<joint name="t" type="fixed"><parent link="tip"/><child link="tool"/></joint>')
    links += ['<link name="tip"/>', '<link name="tool"/>']
    (folder / "telescope.urdf").write_text('<robot name="telescope">' + "".join(links + joints) + "</robot>")
    bends = [f"bend{k}" for k in range(1, N + 1)]
    held = ", ".join([*bends, "tipj"] if virtual else ["tipj"])
    (folder / "telescope.closures.yaml").write_text(
        f"closed_loop: []\ntype: []\nname_mot: [slide]\nname_virtual: [{held}]\ntool_frame: tool\ngravity: [0, 0, -9.81]\n")
    springs = ['[[spring]]\nname = "slide"\njoints = ["slide"]\nmatrix = [[0.0]]\n',
               '[[spring]]\nname = "tip"\njoints = ["tipj"]\nmatrix = [[0.0]]\n']
    for b in bends:  # (L / N) / EI, L = L0 + s
        springs.append(f'[[spring]]\nname = "{b}"\njoints = ["{b}"]\n[[spring.term]]\ngroup = "beam"\nvariable = "slide"\n'
                       f'offset = {L0!r}\ncoefficients = [[[0.0]], [[{1.0 / (N * EI)!r}]]]\n')
    keys = beam_keys if beam_keys is not None else (
        f'along = "slide"\noffset = {L0!r}\nend = "tipj"\ndirection = [1.0, 0.0, 0.0]\nmass = {RHO!r}\nspan = 1.0\n')
    beam = f'[[beam]]\nname = "arm"\nbending = [{", ".join(repr(b) for b in bends)}]\n{keys}{beam_extra}'
    (folder / "telescope.springs.toml").write_text("\n".join(springs) + "\n" + beam + springs_extra)
    return folder
