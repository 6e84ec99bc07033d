"""``hullnav select``: choose feature points with a selection method and report their DOP."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from .common import (
    MAX_CSV_ROWS,
    TIME_LIMIT_S,
    CliError,
    _g,
    _short,
    add_camera_pose_options,
    camera_pose,
    check_camera_options,
    integer,
    print_dop_lines,
    read_points,
    seconds_limit,
    seed_int,
    visible_points,
)

#: What ``--plot`` may write (matplotlib's Agg formats), by the file's extension; none: PNG.
PLOT_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp")


def plot_file(text: str) -> tuple[str, str]:
    """argparse type of ``--plot``: (path, format).  The file written is exactly ``path``: its
    extension gives the format (no extension: PNG, and no ``.png`` appended); an unknown extension
    is refused here, a folder or a missing parent folder by ``run`` before anything runs."""
    p = Path(text)
    if not text or "\x00" in text:
        raise argparse.ArgumentTypeError(f"not a file name: {_short(text)}")
    suffix = p.suffix.lower().lstrip(".")
    if suffix and suffix not in PLOT_FORMATS:
        raise argparse.ArgumentTypeError(
            f"unknown image format {p.suffix!r} in {_short(text)} (known: {', '.join(PLOT_FORMATS)}; no extension: PNG)"
        )
    return text, suffix or "png"


def _check_plot_path(path: str) -> None:
    """Before anything runs (after the matplotlib check): the folder exists, the name is no folder."""
    p = Path(path)
    if p.is_dir():
        raise CliError(f"--plot: {_short(path)} is a folder, not a file")
    if not p.parent.is_dir():
        raise CliError(f"--plot: cannot write {_short(path)}: no such folder {str(p.parent)!r}")


def _method_names() -> list[str]:
    from ..core.select import methods

    return sorted(methods())


def add_parser(sub) -> None:
    names = _method_names()
    p = sub.add_parser(
        "select",
        help="select feature points (the paper's convex hull, and other methods)",
        description="Select k of the visible feature points with a method and print the subset's "
        "PDOP (m/px), ADOP (rad/px) and GDOP. Points outside the image are never selected; "
        "points behind the camera are an error.",
    )
    p.add_argument("points", metavar="POINTS.csv", help="target-frame points, header x,y,z or x,y (metres)")
    p.add_argument(
        "--method", default="hull", metavar="METHOD", help=f"selection method: {', '.join(names)} (default hull)"
    )
    p.add_argument(
        "--k",
        type=integer(1, MAX_CSV_ROWS, "the rows POINTS.csv may have"),
        default=None,
        help="subset size (default: the number of convex hull vertices of the visible points)",
    )
    p.add_argument(
        "--criterion",
        default="pdop",
        choices=["pdop", "adop", "gdop", "logdet"],
        help="what the optimising methods minimise (pdop)",
    )
    p.add_argument("--certify", action="store_true", help="also compute a proven lower bound and the gap")
    p.add_argument(
        "--time-limit",
        type=seconds_limit,
        default=None,
        metavar="S",
        help=f"time limit of the search methods, seconds ({_g(TIME_LIMIT_S[0])}..{_g(TIME_LIMIT_S[1])}); refused "
        "for a method that does not search",
    )
    p.add_argument(
        "--seed", type=seed_int, default=None, help="seed of the random method (0..2**63-1); refused for the others"
    )
    add_camera_pose_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--plot",
        type=plot_file,
        metavar="FILE.png",
        help="draw the image plane with the hull and the selection into exactly FILE (its extension gives "
        f"the format: {', '.join(PLOT_FORMATS)}; none: PNG)",
    )
    p.set_defaults(func=run)


def run(args) -> int:
    from ..core.hull import convex_hull
    from ..core.select import method_options, methods, select

    names = sorted(methods())
    if args.method not in names:
        raise CliError(f"--method: unknown method {args.method!r}; choose from {', '.join(names)}")
    if args.k is not None and args.k < 1:
        raise CliError(f"--k: expected an integer > 0, got {args.k}")
    reads = method_options(args.method)
    for opt, key in (("--seed", "seed"), ("--time-limit", "time_limit")):
        if getattr(args, key) is not None and key not in reads:
            users = ", ".join(m for m in names if key in method_options(m))
            raise CliError(f"{opt}: method {args.method} does not read it (only {users} do), so it would do nothing")
    check_camera_options(args, "select")
    if args.plot:
        _check_plot_path(args.plot[0])
    pts = read_points(args.points)
    cam, pose = camera_pose(args)
    proj = visible_points(cam, pose, pts)
    vis = proj.visible_indices
    if args.k is not None and args.k > vis.size:
        raise CliError(f"--k: {args.k} exceeds the number of visible points ({vis.size} of {len(pts)})")
    sel = select(
        cam,
        pose,
        pts,
        method=args.method,
        k=args.k,
        criterion=args.criterion,
        sigma_px=args.sigma_px,
        certify=args.certify,
        time_limit=args.time_limit,
        seed=args.seed,
    )
    hull = vis[convex_hull(proj.xy[vis])] if vis.size else np.zeros(0, dtype=np.int64)
    res = sel.as_dict()
    res["hull"] = [int(i) for i in hull]
    res["sigma_px"] = args.sigma_px
    res["units"] = {"pdop": "m/px", "adop": "rad/px", "gdop": "mixed (m, rad)/px", "seconds": "s"}
    res = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in res.items()}
    if args.plot:
        from ..report.hull import image_plane

        title = (
            f"{args.method}: k = {sel.k} of {sel.n_visible} visible ({sel.n_points} points)\n"
            f"PDOP {sel.pdop:.4g} m/px   ADOP {sel.adop:.4g} rad/px   GDOP {sel.gdop:.4g}"
        )
        path, fmt = args.plot
        try:
            res["plot"] = image_plane(path, cam, proj.xy, proj.visible, hull, sel.indices, title, fmt=fmt)
        except (OSError, ValueError) as exc:
            raise CliError(f"--plot: cannot write {path}: {exc}") from None
    if args.json:
        print(json.dumps(res))
    else:
        print(f"method   {sel.method} (criterion {sel.criterion})")
        print(f"points   {sel.n_points} ({sel.n_visible} visible); hull {len(hull)} vertices")
        print(f"selected k = {sel.k}: {', '.join(str(int(i)) for i in sel.indices)}")
        print_dop_lines(sel)
        if sel.lower_bound is not None:
            print(f"bound    {sel.lower_bound:.6g} (gap {sel.gap:.3g})")
        print(f"time     {sel.seconds * 1e3:.3f} ms" + (f"  [{sel.status}]" if sel.status != "ok" else ""))
        if args.plot:
            print(f"plot     {res['plot']}")
    return 0
