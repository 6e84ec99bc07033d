"""``hullnav select``: choose feature points with a selection method and report their DOP."""

from __future__ import annotations

import json
import math

import numpy as np

from .common import (
    CliError,
    add_camera_pose_options,
    camera_pose,
    nonneg_int,
    positive_float,
    positive_int,
    print_dop_lines,
    read_points,
    visible_points,
)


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
        type=positive_int,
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
        "--time-limit", type=positive_float, default=None, metavar="S", help="time limit for search methods, seconds"
    )
    p.add_argument("--seed", type=nonneg_int, default=None, help="seed for randomised methods (0..2**63-1)")
    add_camera_pose_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="draw the image plane with the hull and the selection")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..core.hull import convex_hull
    from ..core.select import methods, select

    names = sorted(methods())
    if args.method not in names:
        raise CliError(f"--method: unknown method {args.method!r}; choose from {', '.join(names)}")
    if args.k is not None and args.k < 1:
        raise CliError(f"--k: expected an integer > 0, got {args.k}")
    pts = read_points(args.points)
    cam, pose = camera_pose(args)
    proj = visible_points(cam, pose, pts)
    vis = proj.visible_indices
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
        try:
            res["plot"] = image_plane(args.plot, cam, proj.xy, proj.visible, hull, sel.indices, title)
        except (OSError, ValueError) as exc:
            raise CliError(f"--plot: cannot write {args.plot}: {exc}") from None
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
