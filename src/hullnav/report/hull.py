"""Figure of ``hullnav select --plot``: the image plane with the points, their hull and the selection."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import hullnav.report  # noqa: F401  (sets the Agg backend)


def image_plane(path, camera, xy, visible, hull, selected, title: str, fmt: str | None = None) -> str:
    """Draw the image frame, all projected points (visible ones filled), the convex hull of the
    visible points and the selected points; image y downward as on the sensor. Returns the path.
    ``fmt`` (e.g. "png"): the file format, and then exactly ``path`` is written (matplotlib would
    otherwise append ``.png`` to a name without an extension)."""
    xy = np.asarray(xy, dtype=float)
    vis = np.asarray(visible, dtype=bool)
    sel = np.asarray(selected, dtype=np.int64)
    fig, axs = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1.25, 1]})
    for n, ax in enumerate(axs):
        if camera.width > 0 and camera.height > 0:
            ax.add_patch(
                plt.Rectangle(
                    (-camera.cx, -camera.cy),
                    camera.width,
                    camera.height,
                    fill=False,
                    lw=1.2,
                    color="0.3",
                    label=f"image frame {camera.width:g} x {camera.height:g} px",
                )
            )
        ax.scatter(xy[vis, 0], xy[vis, 1], s=14, color="tab:blue", label=f"visible points ({vis.sum()})", zorder=2)
        out = ~vis & np.isfinite(xy).all(axis=1)
        if out.any():
            ax.scatter(
                xy[out, 0],
                xy[out, 1],
                s=14,
                facecolors="none",
                edgecolors="0.5",
                label=f"outside the image ({out.sum()})",
                zorder=2,
            )
        if len(hull) >= 2:
            h = np.r_[hull, hull[:1]]
            ax.plot(
                xy[h, 0],
                xy[h, 1],
                "-",
                color="tab:orange",
                lw=1.3,
                label=f"convex hull ({len(hull)} vertices)",
                zorder=1,
            )
        ax.scatter(
            xy[sel, 0],
            xy[sel, 1],
            s=90,
            facecolors="none",
            edgecolors="tab:red",
            lw=1.8,
            label=f"selected ({len(sel)})",
            zorder=3,
        )
        ax.set_aspect("equal")
        ax.set_xlabel("x (px from the principal point)")
        ax.set_ylabel("y (px, downward)")
        if n == 1:  # zoom on the points
            fin = xy[np.isfinite(xy).all(axis=1)]
            if len(fin):
                lo, hi = fin.min(axis=0), fin.max(axis=0)
                pad = 0.08 * max(float((hi - lo).max()), 1.0)
                ax.set_xlim(lo[0] - pad, hi[0] + pad)
                ax.set_ylim(lo[1] - pad, hi[1] + pad)
            for i in sel:
                ax.annotate(str(int(i)), xy[i], textcoords="offset points", xytext=(5, 4), fontsize=7, color="tab:red")
            ax.set_title("zoom on the points", fontsize=9)
        else:
            ax.set_title("image plane", fontsize=9)
            ax.legend(fontsize=7, loc="best")
        ax.invert_yaxis()  # image y points down
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110, format=fmt)
    plt.close(fig)
    return str(path)
