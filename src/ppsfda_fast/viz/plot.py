"""Pictures of the real assembly modes, one 3D panel per mode (like paper Figs. 6-7).

Each panel draws the base triangle ``A1 A2 A3``, each limb's two prismatic joints
(``A_i -> C_i = A_i + t_i z_i`` along ``z_i``, then ``C_i -> B_i``, length ``l_i`` at
``gamma_i``), the moving platform ``B1 B2 B3``, and labels.  matplotlib is an optional
extra (``pip install 'ppsfda[plot]'``), imported on first use and drawn with Agg only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ppsfda_fast.api.solve import solve
from ppsfda_fast.errors import InputError, printable
from ppsfda_fast.model.mechanism import Mechanism

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: resolution of every picture, dots per inch
DPI = 100
#: size of one panel, inches
PANEL_INCHES = 4.0
#: panels per row
COLUMNS = 4
_LIMB_COLORS = ("tab:red", "tab:green", "tab:blue")


@dataclass(frozen=True)
class Picture:
    """What was drawn: the number of 3D panels (one per mode) and the size in pixels."""

    panels: int
    width: int
    height: int


#: how to get the pictures
PLOT_INSTALL = "pip install 'ppsfda[plot]'"


def new_figure(width_in: float, height_in: float) -> Figure:
    """A matplotlib figure on the Agg canvas (no pyplot, no global state)."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise ImportError(f"matplotlib is not installed ({PLOT_INSTALL})") from None
    fig = Figure(figsize=(width_in, height_in), dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save_png(fig: Figure, out: str | Path) -> Picture:
    """Write ``fig`` as PNG at its own size (no tight bounding box) and say what it holds."""
    fig.savefig(out, format="png", dpi=DPI)
    width, height = (round(v * DPI) for v in fig.get_size_inches())
    return Picture(panels=sum(ax.name == "3d" for ax in fig.axes), width=width, height=height)


def _label_points(ax, points: np.ndarray, names: list[str], tol: float) -> None:
    """Label points; coincident ones (``A1 = A2 = A3`` on the paper base) share one label."""
    done: list[int] = []
    for i, p in enumerate(points):
        if i in done:
            continue
        same = [j for j in range(len(points)) if np.linalg.norm(points[j] - p) <= tol]
        done += same
        ax.text(*p, " " + "=".join(names[j] for j in same), fontsize=8, zorder=10)


def _draw_mode(ax, mech: Mechanism, C: np.ndarray, B: np.ndarray, limits: np.ndarray) -> None:
    """One panel: base, limbs ``A_i -> C_i -> B_i`` (``C_i`` between the joints), platform."""
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    actuated_t = mech.actuated == "t"
    ax.add_collection3d(Poly3DCollection([mech.A], facecolor="0.8", edgecolor="0.3", alpha=0.5))
    ax.add_collection3d(Poly3DCollection([B], facecolor="gold", edgecolor="darkgoldenrod", alpha=0.6))
    for i, color in enumerate(_LIMB_COLORS):
        ax.plot(
            *np.stack([mech.A[i], C[i]]).T, color=color, lw=3 if actuated_t else 1.2, ls="-" if actuated_t else "--"
        )
        ax.plot(*np.stack([C[i], B[i]]).T, color=color, lw=1.2 if actuated_t else 3, ls="--" if actuated_t else "-")
        ax.scatter(*C[i], color=color, s=10)
    ax.scatter(*B.T, color="k", s=14)
    tol = 1e-9 * float(np.ptp(limits))
    _label_points(ax, mech.A, ["A1", "A2", "A3"], tol)
    _label_points(ax, B, ["B1", "B2", "B3"], tol)
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    ax.set_zlim(*limits[2])
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x", fontsize=8)
    ax.set_ylabel("y", fontsize=8)
    ax.set_zlabel("z", fontsize=8)
    ax.tick_params(labelsize=7, pad=1)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))


def _cube(points: np.ndarray) -> np.ndarray:
    """Equal limits on the three axes around ``points`` (M, 3): rows (low, high) per axis."""
    low, high = points.min(axis=0), points.max(axis=0)
    half = 0.55 * max(float((high - low).max()), 1e-9)
    centre = (low + high) / 2
    return np.stack([centre - half, centre + half], axis=1)


def plot_modes(mech: Mechanism, out: str | Path, inputs: np.ndarray | None = None) -> Picture:
    """Draw every real assembly mode of ``mech`` (at ``inputs``, default its own) into
    the PNG ``out``: one 3D panel per mode, all on the same scale, ``COLUMNS`` per row.
    Refuses (``InputError``) when there is no real mode to draw."""
    if inputs is not None:
        mech = mech.with_inputs(inputs)
    solution = solve(mech)
    n = len(solution.poses)
    values = ", ".join(f"{v:g}" for v in (mech.inputs if mech.inputs is not None else ()))
    if n == 0:
        raise InputError(f"{mech.actuated}: no real assembly mode at {mech.actuated} = ({values}); nothing to plot")
    joints = [mech.A + p.t[:, None] * mech.frames[:, 2] for p in solution.poses]  # A_i + t_i z_i
    limits = _cube(np.concatenate([mech.A, *joints, *(p.B for p in solution.poses)]))
    columns = min(n, COLUMNS)
    rows = -(-n // columns)
    height = PANEL_INCHES * rows + 0.4
    fig = new_figure(PANEL_INCHES * columns, height)
    fig.subplots_adjust(left=0.02, right=0.96, bottom=0.35 / height, top=1 - 0.5 / height, wspace=0.15, hspace=0.1)
    passive = "t" if mech.actuated == "l" else "l"
    fig.suptitle(
        f"{printable(mech.name)}: {n} real assembly mode(s) at {mech.actuated} = ({values})"
        f"   (thick: actuated joint {mech.actuated}, dashed: passive {passive})",
        fontsize=10,
    )
    for k, (pose, C) in enumerate(zip(solution.poses, joints)):
        ax = fig.add_subplot(rows, columns, k + 1, projection="3d")
        _draw_mode(ax, mech, C, pose.B, limits)
        unknowns = pose.t if passive == "t" else pose.l  # the joints that tell the modes apart
        ax.set_title(f"mode {k + 1}: {passive} = ({', '.join(f'{v:.3f}' for v in unknowns)})", fontsize=8)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, lw=2, label=f"limb {i + 1}") for i, c in enumerate(_LIMB_COLORS)]
    handles += [
        Line2D([], [], color="0.3", lw=3, label=f"actuated joint {mech.actuated}"),
        Line2D([], [], color="0.3", lw=1.2, ls="--", label=f"passive joint {passive}"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=8, frameon=False)
    return save_png(fig, out)
