"""The ``spr3pin map`` products: compute the layer maps, global indices, convergence table and symmetry
numbers (:func:`compute`), and write them as PNG, ``.npz``, CSV and JSON, each file atomically
(:func:`write`). Parameters (TOML) and the package version go into every data file."""

from __future__ import annotations

import csv
import io
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from ..io import (  # MANIFEST: written last by write, the files of the run that completed
    MANIFEST,
    jsonable,
    remove_stale_temporaries,
    write_bytes_atomic,
    write_json_atomic,
    write_manifest,
    write_text_atomic,
    write_with_atomic,
)
from ..io import progress as progress_bar
from ..paper.closedform import CUTTING_WRENCH, PAPER_SCALE
from ..spr3.components import GROUPS
from ..spr3.params import Params, dumps
from ..spr3.twists import PARTS
from .parallel import SERIAL, Executor
from .workspace import (
    CLAIMED_PARITY,
    COMPONENTS,
    DEFAULT_CHUNK,
    PAPER_UNITS,
    GlobalIndices,
    LayerGrid,
    Symmetry,
    convergence,
    cylinder_quadrature,
    evaluate,
    global_indices,
    layer_grid,
    limbs,
    mirror_symmetric_params,
    symmetry,
)

#: Quadrature orders of the convergence table; the last is the reference.
CONVERGENCE_ORDERS: tuple[int, ...] = (1, 2, 3, 4, 6, 8, 12, 16, 24)
#: Order of the reported global indices (converged to ~1e-12 relative, see the convergence table).
INDEX_ORDER = 16
#: Order of the rule on which the symmetry is measured.
SYMMETRY_ORDER = 12
#: Twist fields in the map files: the four parts of Eqs. (21)-(22), $t,GL and $t,G (with the completed model,
#: its named terms come after the four parts: :attr:`MapReport.fields`).
SUMS: tuple[str, ...] = ("gravity_limbs", "gravity")
MAP_FIELDS: tuple[str, ...] = PARTS + SUMS
SI_UNITS = ("m", "m", "m", "rad", "rad", "rad")


@dataclass(frozen=True)
class MapReport:
    params: Params
    wrench: np.ndarray
    grid: LayerGrid
    maps: dict[str, np.ndarray]  # MAP_FIELDS -> (n_layers, n_rho, n_theta, 6)
    indices: GlobalIndices
    convergence: list[GlobalIndices]
    symmetry: dict[str, dict[str, Symmetry]]  # case ("paper data", "mirror-symmetric data") -> field -> Symmetry
    model: str = "paper"  # the registered model that computed it (spr3pin.registry.get_split)

    @property
    def fields(self) -> tuple[str, ...]:
        """The map fields: the model's twist parts (:attr:`parts`), $t,GL and $t,G."""
        return self.parts + SUMS

    @property
    def parts(self) -> tuple[str, ...]:
        """The model's twist parts: the paper's four that it gives, then any further term (the completed
        model's); the FE frame's limbs' weight, not split, is the sum $t,GL itself."""
        got = self.indices.parts
        return tuple(k for k in PARTS if k in got) + tuple(k for k in got if k not in PARTS and k not in SUMS)

    @property
    def split_limbs(self) -> bool:
        """True if the model splits the limbs' part into $t,GL' and $t,GL'' (Fig. 11)."""
        return "gravity_limbs_lumped" in self.indices.parts

    @property
    def grouped(self) -> bool:
        """True if the model gives every component group's share (Fig. 12)."""
        return all(g in self.indices.contributions for g in GROUPS)


def compute(params: Params, n_rho: int = 31, n_theta: int | None = None, wrench: Any = CUTTING_WRENCH, *,
            index_order: int = INDEX_ORDER, orders: tuple[int, ...] = CONVERGENCE_ORDERS,
            symmetry_order: int = SYMMETRY_ORDER, chunk: int = DEFAULT_CHUNK, progress: bool = False,
            model: str = "paper", executor: Executor = SERIAL) -> MapReport:
    """All the products of ``spr3pin map`` for one parameter set and external wrench, by the registered model
    ``model`` (the closed forms ``"paper"``, ``"completed"``, the Pinocchio routes, the FE frame ``"fe"``:
    what :func:`spr3pin.registry.get_split` gives); the chunks of poses and nodes evaluated on ``executor``
    (the same bits whatever the executor)."""
    with executor.connected() as ex:
        return _compute(params, n_rho, n_theta, wrench, index_order, orders, symmetry_order, chunk, progress, model, ex)


def _compute(params: Params, n_rho: int, n_theta: int | None, wrench: Any, index_order: int, orders: tuple[int, ...],
             symmetry_order: int, chunk: int, progress: bool, model: str, ex: Executor) -> MapReport:
    w = np.asarray(wrench, float)
    grid = layer_grid(params.workspace, n_rho, n_theta)
    parts = evaluate(params, grid.poses, w, chunk=chunk, progress=progress, model=model, executor=ex)
    parts["gravity_limbs"] = limbs(parts)
    parts["gravity"] = parts["gravity_platform"] + parts["gravity_limbs"]
    maps = {k: grid.unflatten(v) for k, v in parts.items()}
    quad = cylinder_quadrature(params.workspace, index_order)
    idx = global_indices(params, quad, w, chunk=chunk, progress=progress, model=model, executor=ex)
    conv = convergence(params, tuple(orders), w, chunk=chunk, progress=progress, model=model, executor=ex)
    squad = cylinder_quadrature(params.workspace, symmetry_order)
    sym = {
        case: symmetry(p, squad, chunk=chunk, progress=progress, model=model, executor=ex)
        for case, p in (("paper data", params), ("mirror-symmetric data", mirror_symmetric_params(params)))
    }
    return MapReport(params=params, wrench=w, grid=grid, maps=maps, indices=idx, convergence=conv, symmetry=sym,
                     model=model)


# ------------------------------------------------------------------------------------------ text


def _header(report: MapReport, what: str) -> list[str]:
    lines = [f"spr3pin {__version__}: {what}", f"model: {report.model}", "external wrench [Fx Fy Fz Mx My Mz] (N, N m) at P in {R}: "
             + " ".join(f"{v:g}" for v in report.wrench), "parameters (TOML):"]
    return lines + dumps(report.params).splitlines()


def _csv(report: MapReport, what: str, header: list[str], rows: list[list[Any]]) -> str:
    buf = io.StringIO()
    for line in _header(report, what):
        buf.write(f"# {line}\n" if line else "#\n")
    wr = csv.writer(buf, lineterminator="\n")
    wr.writerow(header)
    for r in rows:
        wr.writerow([f"{v:.12g}" if isinstance(v, (float, np.floating)) else v for v in r])
    return buf.getvalue()


def _cols(prefix: str) -> list[str]:
    return [f"{prefix}_{c}_{u}" for c, u in zip(COMPONENTS, SI_UNITS)]


def maps_csv(report: MapReport) -> str:
    """One row per grid point (layer, rho, theta): x, y, z (m), rho (m), theta (rad) and every map field (SI)."""
    g = report.grid
    P = g.poses
    _Z, Rh, Th = np.meshgrid(g.z, g.rho, g.theta, indexing="ij")
    header = ["x_m", "y_m", "z_m", "rho_m", "theta_rad"] + [c for k in report.fields for c in _cols(k)]
    vals = np.concatenate([P, Rh.reshape(-1, 1), Th.reshape(-1, 1)] + [report.maps[k].reshape(-1, 6) for k in report.fields], axis=1)
    rows = [[float(t) for t in v] for v in vals]
    return _csv(report, "deflection maps on the layers z = H, H + h/2, H + h, polar grid about the workspace axis "
                "(x, y) = (0, -f) (SI units)", header, rows)


def indices_rows(report: MapReport) -> list[list[Any]]:
    idx = report.indices
    rows = [["all", k] + list(idx.parts[k]) for k in report.parts]
    if not report.split_limbs:
        rows.append(["all", "gravity_limbs"] + list(limbs(idx.parts)))
    rows.append(["all", "gravity"] + list(idx.gravity))
    for g in idx.contributions:
        rows += [[g, k] + list(idx.contributions[g][k]) for k in report.parts]
        rows.append([g, "gravity"] + list(idx.group_gravity(g)))
    return rows


def indices_csv(report: MapReport) -> str:
    o = report.indices.order
    return _csv(report, f"global indices, the second Eq. (33): volume means over the task workspace (SI units); "
                f"quadrature n_rho, n_theta, n_z = {o[0]}, {o[1]}, {o[2]} ({report.indices.n_points} nodes)",
                ["group", "part"] + _cols("mean"), indices_rows(report))


def convergence_rows(report: MapReport) -> list[list[Any]]:
    ref = report.convergence[-1]
    rows = []
    for gi in report.convergence:
        dg = np.abs(gi.gravity - ref.gravity).max() / np.abs(ref.gravity).max()
        de = np.abs(gi.external - ref.external).max() / np.abs(ref.external).max()
        rows.append(list(gi.order) + [gi.n_points] + list(gi.gravity) + list(gi.external) + [dg, de])
    return rows


def convergence_csv(report: MapReport) -> str:
    header = (["n_rho", "n_theta", "n_z", "nodes"] + _cols("Phi_G") + _cols("Phi_E")
              + ["max_rel_diff_G_to_last", "max_rel_diff_E_to_last"])
    return _csv(report, "convergence of the global indices with the quadrature order (SI units)", header,
                convergence_rows(report))


def symmetry_rows(report: MapReport) -> list[list[Any]]:
    rows = []
    for case, fields in report.symmetry.items():
        for f, s in fields.items():
            for c in range(6):
                rows.append([case, f, COMPONENTS[c], "symmetric" if CLAIMED_PARITY[c] > 0 else "antisymmetric",
                             float(s.rms_fraction[c]), float(s.max_abs[c]), float(s.rms[c])])
    return rows


def symmetry_csv(report: MapReport) -> str:
    return _csv(report, "mirror parity about the y-O-z plane: the part of the wrong parity, (t(p) - S t(Mp))/2, "
                "volume RMS / RMS of the component, and its max magnitude (SI units)",
                ["case", "field", "component", "claimed", "wrong_parity_rms_fraction", "wrong_parity_max_abs_SI", "rms_SI"],
                symmetry_rows(report))


def format_tables(report: MapReport) -> str:
    """Markdown tables (paper units) of the global indices, their convergence and the symmetry check."""
    idx = report.indices
    u = PAPER_UNITS
    out = [(f"Global indices Phi (second Eq. 33), volume means over the task workspace, model {report.model}, quadrature "
           f"n_rho, n_theta, n_z = {idx.order[0]}, {idx.order[1]}, {idx.order[2]} ({idx.n_points} nodes):"), ""]
    out.append("| quantity | " + " | ".join(f"{c} ({un})" for c, un in zip(COMPONENTS, u)) + " |")
    out.append("|---" * 7 + "|")

    def row(label: str, v: np.ndarray) -> str:
        return f"| {label} | " + " | ".join(f"{x:.5g}" for x in v * PAPER_SCALE) + " |"

    out.append(row("Phi_t,G (gravity)", idx.gravity))
    for g in idx.contributions:
        out.append(row(f"  from {g}", idx.group_gravity(g)))
    out.append(row("Phi_t,GP (platform)", idx.parts["gravity_platform"]))
    if report.split_limbs:
        out.append(row("Phi_t,GL' (limbs, lumped)", idx.parts["gravity_limbs_lumped"]))
        out.append(row("Phi_t,GL'' (limbs, distributed)", idx.parts["gravity_limbs_distributed"]))
    else:
        out.append(row("Phi_t,GL (limbs, not split by this model)", limbs(idx.parts)))
    for t in report.parts:
        if t not in PARTS:
            out.append(row(f"Phi of {t} (limbs, completed)", idx.parts[t]))
    out.append(row("Phi_t,E (cutting wrench)", idx.external))
    for g in idx.contributions:
        out.append(row(f"  from {g}", idx.contributions[g]["external"]))
    out += ["", "Convergence of the means with the quadrature order n (n_rho = n_z = n, n_theta = 4n):", ""]
    out.append("| n | nodes | Phi_G(2) (mm) | Phi_G(3) (mm) | Phi_G(4) (1e-4 rad) | Phi_E(1) (mm) | Phi_E(5) (1e-4 rad) | max rel. diff. to last |")
    out.append("|---" * 8 + "|")
    for r, gi in zip(convergence_rows(report), report.convergence):
        g, e = gi.gravity * PAPER_SCALE, gi.external * PAPER_SCALE
        out.append(f"| {gi.order[0]} | {gi.n_points} | {g[1]:.12f} | {g[2]:.12f} | {g[3]:.12f} | {e[0]:.12f} | {e[4]:.12f} | "
                   f"{max(r[-2], r[-1]):.1e} |")
    out += ["", ("Mirror parity about the y-O-z plane of $t,G: RMS of the wrong-parity part / RMS of the component "
            "(claimed: 2, 3, 4 symmetric; 1, 5, 6 antisymmetric):"), ""]
    out.append("| data | " + " | ".join(f"{c} ({'sym' if CLAIMED_PARITY[i] > 0 else 'anti'})" for i, c in enumerate(COMPONENTS)) + " |")
    out.append("|---" * 7 + "|")
    for case, fields in report.symmetry.items():
        out.append(f"| {case} | " + " | ".join(f"{v:.2e}" for v in fields["gravity"].rms_fraction) + " |")
    for case, fields in report.symmetry.items():
        out.append(f"| {case}: max wrong-parity part ({', '.join(u[:1])}/{u[3]}) | "
                   + " | ".join(f"{v:.2e}" for v in fields["gravity"].max_abs * PAPER_SCALE) + " |")
    return "\n".join(out) + "\n"


def compare_models(reports: dict[str, MapReport]) -> str:
    """Markdown tables (paper units) of how the workspace means and Fig. 12's ranking move between models:
    ``reports`` model -> :class:`MapReport` (same parameters and wrench; the first is the reference)."""
    names = list(reports)
    ref = reports[names[0]].indices
    comps = (1, 2, 3)  # dy, dz, dthx: the components of the second Eq. (33)
    head = " | ".join(f"{COMPONENTS[c]} ({PAPER_UNITS[c]})" for c in comps)
    out = [(f"Workspace means Phi_t,G under gravity by model (quadrature order {ref.order[0]}), and the change from "
            f"{names[0]}:"), "", f"| model | {head} |", "|---" * (len(comps) + 1) + "|"]
    for m in names:
        g = reports[m].indices.gravity * PAPER_SCALE
        out.append(f"| {m} | " + " | ".join(f"{g[c]:.6g}" for c in comps) + " |")
    for m in names[1:]:
        g, g0 = reports[m].indices.gravity * PAPER_SCALE, ref.gravity * PAPER_SCALE
        out.append(f"| {m} − {names[0]} | " + " | ".join(f"{g[c] - g0[c]:+.4g} ({(g[c] - g0[c]) / abs(g0[c]):+.2%})"
                                                         for c in comps) + " |")
        for t in reports[m].parts[len(PARTS):]:
            v = reports[m].indices.parts[t] * PAPER_SCALE
            out.append(f"| of which {t} | " + " | ".join(f"{v[c]:+.4g}" for c in comps) + " |")
    out += ["", ("Fig. 12 by model: each component group's share of Phi_t,G (contribution / mean) and its rank by "
                 "|share|:"), "", "| group | " + " | ".join(f"{m}: {COMPONENTS[c]}" for c in comps for m in names) + " |",
            "|---" * (len(comps) * len(names) + 1) + "|"]
    share: dict[tuple[str, int], dict[str, float]] = {}
    for m in names:
        idx = reports[m].indices
        for c in comps:
            share[(m, c)] = {g: float(idx.group_gravity(g)[c] / idx.gravity[c]) for g in GROUPS}
    rank = {key: {g: r + 1 for r, g in enumerate(sorted(v, key=lambda g: -abs(v[g])))} for key, v in share.items()}
    for g in GROUPS:
        out.append(f"| {g} | " + " | ".join(f"{share[(m, c)][g]:.1%} (#{rank[(m, c)][g]})" for c in comps for m in names) + " |")
    moved = [f"{COMPONENTS[c]}" for c in comps if any(rank[(m, c)] != rank[(names[0], c)] for m in names[1:])]
    out += ["", "The ranking of the groups " + (f"changes for {', '.join(moved)}." if moved else
                                                 "is the same for every model and component.")]
    return "\n".join(out) + "\n"


def summary(report: MapReport) -> dict[str, Any]:
    from ..spr3.robot import PAPER_FRAME  # the paper's {R} (imports Pinocchio: only when a map is written)

    idx = report.indices
    return {
        "spr3pin_version": __version__,
        "model": report.model,
        "wrench": report.wrench,
        "axes": PAPER_FRAME,
        "units": "SI: m, rad (twists at P, in {R}: the URDF frame paper_R)",
        "grid": {"n_rho": len(report.grid.rho), "n_theta": len(report.grid.theta), "layers_z": report.grid.z},
        "global_indices": {
            "order": idx.order, "nodes": idx.n_points, "parts": idx.parts, "gravity": idx.gravity,
            "contributions": idx.contributions, "gravity_by_group": {g: idx.group_gravity(g) for g in idx.contributions},
        },
        "convergence": [{"order": gi.order, "nodes": gi.n_points, "gravity": gi.gravity, "external": gi.external}
                        for gi in report.convergence],
        "symmetry": {case: {f: {"wrong_parity_rms_fraction": s.rms_fraction, "wrong_parity_max_abs": s.max_abs, "rms": s.rms}
                            for f, s in fields.items()} for case, fields in report.symmetry.items()},
        "claimed_parity": CLAIMED_PARITY,
        "params_toml": dumps(report.params),
    }


# ------------------------------------------------------------------------------------------ files

FIGURES = ("fig9_gravity.png", "fig9_external.png", "fig10_platform_limbs.png", "fig11_limbs_lumped_distributed.png",
           "fig12_contributions_gravity.png", "fig12_contributions_external.png", "quadrature_convergence.png")
DATA = ("maps.npz", "maps.csv", "global_indices.csv", "convergence.csv", "symmetry.csv", "indices.json",
        "tables.md", "params.toml")


def figure_makers(report: MapReport, reuse: bool = False) -> dict[str, Callable[[], Any]]:
    """name -> a function that draws that matplotlib Figure (so that a caller can show progress per figure).
    A model that does not split the limbs' part (the FE frame) has no Fig. 11; one without every component
    group's share (the FE frame) no Fig. 12 (:func:`left_out_figures`).

    ``reuse``: the figures of one layout share one Figure (``workspace_plots.FrameCache``: Fig. 9's two, and
    Figs. 10 and 11 with the paper model), each valid until the next one of its layout is made -- for a caller
    that saves each figure before it makes the next (:func:`write`)."""
    from .workspace_plots import (
        FrameCache,
        contributions_figure,
        convergence_figure,
        layers_figure,
        split_figure,
    )

    frames = FrameCache() if reuse else None

    g, m = report.grid, report.maps
    mid = 1  # z = H + h/2
    by = "" if report.model == "paper" else f" ({report.model} model)"
    limb_rows = [("lumped", "$t,GL'", m["gravity_limbs_lumped"][mid]), ("distributed", "$t,GL''", m["gravity_limbs_distributed"][mid])] \
        if report.split_limbs else []
    terms = tuple(t for t in report.parts if t not in PARTS)
    if terms:
        limb_rows.append(("named terms", "terms", sum(m[t][mid] for t in terms)))
    wtxt = "[" + ", ".join(f"{v:g}" for v in report.wrench) + "] N, N m"
    conv_orders = [gi.order[0] for gi in report.convergence]
    conv_means = np.array([np.concatenate([gi.gravity[1:4] * PAPER_SCALE[1:4], gi.external[[0, 4]] * PAPER_SCALE[[0, 4]]])
                           for gi in report.convergence])
    makers = {
        "fig9_gravity.png": partial(layers_figure, g, m["gravity"], f"Fig. 9: deflection under gravity $t,G over the task workspace{by}", "$t,G",
                                    frames=frames),
        "fig9_external.png": partial(layers_figure, g, m["external"], f"Deflection under the external wrench {wtxt}: $t,E{by}", "$t,E",
                                     frames=frames),
        "fig10_platform_limbs.png": partial(split_figure,
            g, [("platform", "$t,GP", m["gravity_platform"][mid]), ("limbs", "$t,GL", m["gravity_limbs"][mid])], (1, 2, 3),
            f"Fig. 10: $t,G(2..4) from the platform's and the limbs' weight at z = H + h/2 = {g.z[mid] * 1e3:.0f} mm{by}",
            frames=frames),
        "fig11_limbs_lumped_distributed.png": partial(split_figure,
            g, limb_rows, (1, 2, 3),
            f"Fig. 11: limb part split into $t,GL' and $t,GL''{' and the named terms' if terms else ''} at z = {g.z[mid] * 1e3:.0f} mm{by}",
            frames=frames),
        "fig12_contributions_gravity.png": partial(contributions_figure,
            report.indices, "gravity", (1, 2, 3), f"Fig. 12: contributions of the component groups to the workspace means of $t,G{by}"),
        "fig12_contributions_external.png": partial(contributions_figure,
            report.indices, "external", tuple(range(6)), f"Contributions of the component groups to the workspace means of $t,E (wrench {wtxt}){by}"),
        "quadrature_convergence.png": partial(convergence_figure,
            conv_orders, conv_means, ["Φ_G(2)", "Φ_G(3)", "Φ_G(4)", "Φ_E(1)", "Φ_E(5)"],
            "Convergence of the global indices (second Eq. 33)"),
    }
    return {k: v for k, v in makers.items() if k not in left_out_figures(report)}


def left_out_figures(report: MapReport) -> dict[str, str]:
    """The figures of :data:`FIGURES` that ``report``'s model has no counterpart for: name -> why."""
    out = {}
    if not report.split_limbs:
        out["fig11_limbs_lumped_distributed.png"] = f"model {report.model} does not split the limbs' part into $t,GL' and $t,GL''"
    if not report.grouped:
        for name in ("fig12_contributions_gravity.png", "fig12_contributions_external.png"):
            out[name] = f"model {report.model} gives no share per component group"
    return out



#: The figures that share one frame with ``figure_makers(reuse=True)``, made in this order (one task each when
#: :func:`write` is given an executor; a figure the model has no counterpart for left out of its group).
FIGURE_GROUPS: tuple[tuple[str, ...], ...] = (FIGURES[:2], FIGURES[2:4], FIGURES[4:])


def render_figures(task: tuple[MapReport, tuple[str, ...], int]) -> list[bytes]:
    """The PNG files (bytes) of the figures ``names`` of ``report`` at ``dpi``, ``task`` = (report, names, dpi):
    the bytes :func:`write` writes serially (the same code; a task of an executor)."""
    from .workspace_plots import save_png

    report, names, dpi = task
    makers = figure_makers(report, reuse=True)
    out = []
    for name in names:
        buf = io.BytesIO()
        save_png(makers[name](), buf, dpi=dpi)
        out.append(buf.getvalue())
    return out


def figures(report: MapReport) -> dict[str, Any]:
    """name -> matplotlib Figure."""
    return {name: make() for name, make in figure_makers(report).items()}


def write(report: MapReport, out: Path, *, with_figures: bool = True, dpi: int = 110, progress: bool = False,
          executor: Executor = SERIAL) -> list[Path]:
    """Write every product into ``out`` (created), each file atomically; returns the paths.

    An interrupted run is visible and never mistaken for a complete one: the temporary files a killed run
    left are removed first, the old :data:`MANIFEST` is removed before the first file is replaced, and the
    new one (listing this run's files) is written last. A folder whose manifest is missing, or does not list
    a file, holds an incomplete or older run. ``progress``: a progress bar over the figures (drawing and saving
    them is most of the time), on stderr. ``executor``: other than serial, the figures are drawn on it, one task
    per :data:`FIGURE_GROUPS` group (:func:`render_figures`: the same bytes), and written here."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temporaries(out, (*DATA, *FIGURES, MANIFEST))
    (out / MANIFEST).unlink(missing_ok=True)
    written = []
    meta = {"spr3pin_version": np.array(__version__), "params_toml": np.array(dumps(report.params)),
            "wrench": report.wrench, "layout": np.array("maps[field]: (layer, rho, theta, component); x, y: (rho, theta)"),
            "units": np.array("SI: positions m; twists [dx dy dz] m, [dthx dthy dthz] rad, at P in {R}"),
            "fields": np.array(report.fields), "model": np.array(report.model), "components": np.array(COMPONENTS)}
    g = report.grid
    x, y = g.xy
    arrays = {"rho": g.rho, "theta": g.theta, "z": g.z, "x": x, "y": y, **report.maps}
    payload: dict[str, Any] = {**arrays, **meta}
    written.append(write_with_atomic(out / "maps.npz", lambda p: np.savez_compressed(p, **payload)))
    written.append(write_text_atomic(out / "maps.csv", maps_csv(report)))
    written.append(write_text_atomic(out / "global_indices.csv", indices_csv(report)))
    written.append(write_text_atomic(out / "convergence.csv", convergence_csv(report)))
    written.append(write_text_atomic(out / "symmetry.csv", symmetry_csv(report)))
    written.append(write_json_atomic(out / "indices.json", jsonable(summary(report))))
    written.append(write_text_atomic(out / "tables.md", format_tables(report)))
    written.append(write_text_atomic(out / "params.toml", dumps(report.params)))
    if with_figures and (executor.workers != 1 or executor.scheduler is not None):
        drawn = figure_makers(report)
        groups = [names for names in (tuple(n for n in g if n in drawn) for g in FIGURE_GROUPS) if names]
        pngs = executor.map(render_figures, [(report, names, dpi) for names in groups], progress=progress, desc="figures")
        for names, blobs in zip(groups, pngs):
            written += [write_bytes_atomic(out / name, blob) for name, blob in zip(names, blobs)]
    elif with_figures:
        from .workspace_plots import save_png

        makers = figure_makers(report, reuse=True)
        for name in progress_bar(makers, desc="figures", unit="figure", enabled=progress):
            fig = makers[name]()
            written.append(write_with_atomic(out / name, partial(save_png, fig, dpi=dpi)))
    written.append(write_manifest(out, written, __version__))  # hashes of what this run wrote, not read back
    return written


__all__ = ["DATA", "FIGURES", "FIGURE_GROUPS", "PAPER_UNITS", "MapReport", "compare_models", "compute", "figure_makers", "figures", "format_tables",
           "left_out_figures", "render_figures", "write"]
