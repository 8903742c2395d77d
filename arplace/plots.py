"""Pictures of ARPlaces and of what was learned, after the paper's figures; PNG files, atomically.

matplotlib is imported inside the functions, through its object API and the Agg canvas (no
pyplot, no global backend switch). All coordinates are in the edge frame: x from the edge into
the table (drawn to the right, the table shaded), y along the edge.

- `plot_arplace`: a heat map red -> white -> green with isolines at 0.2 and 0.8, the objects and
  the table edge (figure 1).
- `plot_data_map`: the trials of every object pose with the SVM boundaries (figure 6).
- `plot_modes`: the first deformation modes of the PDM between their extreme weights (figure 8).
- `plot_merge`: places side by side with their merge (figure 12).
- `plot_learning_curve`: accuracy against training-set size (figure 18).
"""

from __future__ import annotations

import math
import os

import numpy as np

from arplace.acquisition.dataset import Dataset
from arplace.files import atomic_path
from arplace.learning.accuracy import LearningCurve
from arplace.online.model import ArmModel
from arplace.online.place import ARPlace

MUG_RADIUS = 0.04
HANDLE = 0.07


def new_figure(cols: int, rows: int, size: tuple[float, float]):  # -> matplotlib Figure
    """A figure of `cols` x `rows` panels of `size` inches each, on its own Agg canvas (no
    pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(size[0] * cols, size[1] * rows), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: str | os.PathLike) -> None:
    """Write a figure as PNG, atomically."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")


def _cmap():
    from matplotlib.colors import LinearSegmentedColormap

    return LinearSegmentedColormap.from_list("arplace", ["#c62828", "#ffffff", "#2e7d32"])


def _draw_table(ax, x_hi: float) -> None:
    lo, hi = ax.get_ylim()
    ax.axvline(0.0, color="black", lw=1.5)
    ax.axvspan(0.0, max(x_hi, 0.5), color="#d7ccc8", zorder=0)
    ax.set_ylim(lo, hi)


def _draw_object(ax, dx: float, y: float, dpsi: float) -> None:
    from matplotlib.patches import Circle

    ax.add_patch(Circle((dx, y), MUG_RADIUS, fc="#90caf9", ec="black", lw=1, zorder=5))
    a = math.pi + dpsi                      # the handle's direction (projection.locations)
    ax.plot([dx + MUG_RADIUS * math.cos(a), dx + HANDLE * math.cos(a)],
            [y + MUG_RADIUS * math.sin(a), y + HANDLE * math.sin(a)], color="black", lw=3, zorder=5)


def _heat(ax, place: ARPlace, title: str | None = None, colorbar: bool = True) -> None:
    c = place.cell
    extent = (place.xs[0] - c / 2, place.xs[-1] + c / 2, place.ys[0] - c / 2, place.ys[-1] + c / 2)
    im = ax.imshow(place.probabilities.T, origin="lower", extent=extent, cmap=_cmap(), vmin=0.0,
                   vmax=1.0, interpolation="nearest", aspect="equal")
    if place.probabilities.max() > 0.2 and min(place.shape) > 1:
        cs = ax.contour(place.xs, place.ys, place.probabilities.T, levels=[0.2, 0.8],
                        colors=["#7f0000", "#003300"], linewidths=1)
        ax.clabel(cs, fmt="%.1f", fontsize=7)
    ax.set_facecolor("#eeeeee")                       # outside the map: not computed
    x, y, p = place.best()
    ax.plot([x], [y], marker="+", color="black", ms=10, mew=2)
    edge_frame = place.yaw is None                    # a union's grid is not an edge frame
    right = max(extent[1], max((o[0] for o in place.objects), default=extent[1])) + 0.15
    ax.set_xlim(extent[0], right if edge_frame else max(right - 0.15, extent[1]))
    ax.set_ylim(extent[2], extent[3])
    if edge_frame:
        _draw_table(ax, right)
    for o in place.objects:
        _draw_object(ax, *o)
    ax.set_xlabel("Δx_rob (m)" if edge_frame else "x (m)")
    ax.set_ylabel("Δy_rob (m)" if edge_frame else "y (m)")
    ax.set_title(title or f"ARPlace {place.arm}: best P {p:.2f} at ({x:.2f}, {y:.2f})", fontsize=9)
    if colorbar:
        ax.figure.colorbar(im, ax=ax, label="P(success)", shrink=0.8)


def plot_arplace(place: ARPlace, path: str | os.PathLike, title: str | None = None) -> None:
    """The heat map of one ARPlace (figure 1)."""
    fig = new_figure(1, 1, (5.0, 6.0))
    _heat(fig.add_subplot(1, 1, 1), place, title)
    fig.tight_layout()
    save_figure(fig, path)


def plot_merge(places: list[ARPlace], merged: ARPlace, path: str | os.PathLike) -> None:
    """The places and their merge side by side (figure 12)."""
    panels = list(places) + [merged]
    fig = new_figure(len(panels), 1, (4.0, 5.5))
    for k, p in enumerate(panels):
        label = "merged: " if k == len(panels) - 1 else ""
        x, y, prob = p.best()
        _heat(fig.add_subplot(1, len(panels), k + 1), p,
              f"{label}{p.arm}, best P {prob:.2f}", colorbar=k == len(panels) - 1)
    fig.tight_layout()
    save_figure(fig, path)


def model_name(model: ArmModel) -> str:
    """How a figure names an arm model: "right arm", "right arm, put-down (other hand free)"."""
    if model.action == "pick-up":
        return f"{model.arm} arm"
    return f"{model.arm} arm, put-down (other hand {model.other_hand})"


def plot_data_map(model: ArmModel, data: Dataset, path: str | os.PathLike) -> None:
    """The trials of each object pose and the learned boundaries (figure 6).

    Green squares: successes; red dots: executed failures; pale dots: pre-filtered failures;
    dark green: the SVM boundary; blue dots and dashes: its landmarks and the boundary the model
    reconstructs from the object pose.
    """
    poses = model.object_poses
    xs_obj, psis = np.unique(poses[:, 0]), np.unique(poses[:, 1])
    rows, cols = len(xs_obj), len(psis)
    fig = new_figure(cols, rows, (2.6, 3.0))
    x0, x1, y0, y1 = model.rect
    for k, (dx, dpsi) in enumerate(poses):
        r, c = int(np.searchsorted(xs_obj, dx)), int(np.searchsorted(psis, dpsi))
        ax = fig.add_subplot(rows, cols, r * cols + c + 1)
        t = data.at_object_pose((dx, dpsi))
        ok, pre = t.success, t.prefiltered
        ax.scatter(*t.bases[pre].T, s=6, c="#ef9a9a", alpha=0.5, lw=0)
        ax.scatter(*t.bases[~ok & ~pre].T, s=10, c="#c62828", lw=0)
        ax.scatter(*t.bases[ok].T, s=12, c="#2e7d32", marker="s", lw=0)
        cont = np.vstack([model.contours[k], model.contours[k][:1]])
        ax.plot(*cont.T, color="#1b5e20", lw=1.5)
        gsm = model.boundary(dx, dpsi)
        ax.plot(*np.vstack([gsm, gsm[:1]]).T, color="#1565c0", lw=1, ls="--")
        ax.plot(*model.landmarks[k].T, ".", color="#1565c0", ms=3)
        ax.set_xlim(x0 - 0.05, 0.05 + max(dx, 0.0) + MUG_RADIUS)
        ax.set_ylim(y0 - 0.05, y1 + 0.05)
        ax.set_aspect("equal")
        _draw_table(ax, 0.05 + dx + MUG_RADIUS)
        _draw_object(ax, dx, 0.0, dpsi)
        what = "" if model.action == "pick-up" else "target "
        ax.set_title(f"{what}Δx_obj {dx:.2f}, Δψ_obj {dpsi:.2f}", fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle(f"{model_name(model)}: trials and boundaries", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def plot_modes(model: ArmModel, path: str | os.PathLike, modes: int = 3, steps: int = 5) -> None:
    """The first `modes` PDM modes, each between its extreme training weights (figure 8)."""
    weights = model.pdm.weights(model.landmarks)
    modes = min(modes, weights.shape[1])
    if modes == 0:
        raise ValueError("the PDM has no modes to draw")
    fig = new_figure(modes, 1, (3.2, 4.2))
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    for j in range(modes):
        ax = fig.add_subplot(1, modes, j + 1)
        for s, w in enumerate(np.linspace(weights[:, j].min(), weights[:, j].max(), steps)):
            b = np.zeros(modes)
            b[j] = w
            poly = model.pdm.reconstruct(b[None])[0]
            ax.plot(*np.vstack([poly, poly[:1]]).T, color=cmap(s / max(steps - 1, 1)), lw=1.2)
        mean = model.pdm.reconstruct(np.zeros((1, 1)))[0]
        ax.plot(*np.vstack([mean, mean[:1]]).T, color="black", lw=1.5, ls=":")
        ax.set_aspect("equal")
        ax.set_title(f"mode {j + 1}: {100 * model.pdm.energy[j]:.1f} % of the energy", fontsize=9)
        ax.set_xlabel("Δx_rob (m)")
        ax.set_ylabel("Δy_rob (m)")
    fig.suptitle(f"{model_name(model)}: deformation modes", fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)


def plot_learning_curve(curve: LearningCurve, path: str | os.PathLike, title: str | None = None
                        ) -> None:
    """Held-out accuracy against training-set size, with and without pre-filtering (figure 18)."""
    fig = new_figure(1, 1, (5.5, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    ax.errorbar(curve.sizes, curve.all_mean, yerr=curve.all_std, marker="o", ms=3, capsize=2,
                label="all trials drawn")
    ok = np.isfinite(curve.filtered_mean)
    ax.errorbar(curve.sizes[ok], curve.filtered_mean[ok], yerr=curve.filtered_std[ok], marker="s",
                ms=3, capsize=2, label="pre-filtered trials free (size = executed trials)")
    ax.set_xlabel("training trials per object pose")
    ax.set_ylabel("held-out accuracy")
    ax.set_ylim(min(0.5, float(np.nanmin(curve.all_mean)) - 0.05), 1.0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title or f"accuracy on {curve.test_trials} held-out trials over {curve.poses} "
                          "object poses", fontsize=9)
    fig.tight_layout()
    save_figure(fig, path)
