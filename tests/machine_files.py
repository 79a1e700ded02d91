"""The one writer of the machines the tests write as files (``--robot DIR``): NAME.urdf, NAME.closures.yaml
and NAME.springs.toml, and a one-joint spring block of a springs file (tests/sixdof.py's 6R arm,
tests/closedloop/stewart_files.py's irregular 6-UPS platform)."""

from __future__ import annotations

from pathlib import Path


def write_files(folder: Path, name: str, urdf_text: str, closures: str, springs: list[str]) -> Path:
    """NAME.urdf, NAME.closures.yaml and NAME.springs.toml in ``folder`` (returned)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.urdf").write_text(urdf_text)
    (folder / f"{name}.closures.yaml").write_text(closures)
    (folder / f"{name}.springs.toml").write_text("\n".join(['format = "spr3pin-springs/1"', "", *springs]))
    return folder


def spring(name: str, joint: str, value: float, group: str, kind: str = "stiffness") -> list[str]:
    """A one-joint block of a springs file: ``kind`` "stiffness" (value in N/m or N m/rad) or "compliance"."""
    return ["[[spring]]", f'name = "{name}"', f'joints = ["{joint}"]', f'kind = "{kind}"', f'group = "{group}"',
            f"matrix = [[{float(value)!r}]]", ""]
