"""``hullnav dop``: the DOP of a point set (or a subset of it) at one pose."""

from __future__ import annotations

import json

import numpy as np

from .common import (
    CliError,
    add_camera_pose_options,
    camera_pose,
    check_camera_options,
    index_list,
    print_dop_lines,
    read_points,
    visible_points,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "dop",
        help="DOP of a feature-point set",
        description="PDOP (m/px), ADOP (rad/px) and GDOP of a feature-point set. Points "
        "outside the image are left out and counted; points behind the camera are an error.",
    )
    p.add_argument("points", metavar="POINTS.csv", help="target-frame points, header x,y,z or x,y (metres)")
    p.add_argument("--subset", type=index_list, metavar="I,J,...", help="0-based rows of POINTS.csv to use")
    add_camera_pose_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..core.model import dop

    check_camera_options(args, "dop")
    pts = read_points(args.points)
    cam, pose = camera_pose(args)
    proj = visible_points(cam, pose, pts)
    vis = proj.visible
    if args.subset is not None:
        sub = np.asarray(args.subset, dtype=np.int64)
        bad = sub[(sub < 0) | (sub >= len(pts))]
        if bad.size:
            raise CliError(f"--subset: row {bad[0]} out of range (POINTS.csv has {len(pts)} points)")
        if len(set(sub.tolist())) != len(sub):
            raise CliError("--subset: duplicate row")
        out = sub[~vis[sub]]
        if out.size:
            raise CliError(f"--subset: row {out[0]} is outside the image")
        used = sub
    else:
        used = proj.visible_indices
    if used.size < 4:
        raise CliError(f"need at least 4 visible points, got {used.size} (of {len(pts)})")
    d = dop(cam, pose, pts, subset=used, sigma_px=args.sigma_px)
    res = {
        "pdop": d.pdop,
        "adop": d.adop,
        "gdop": d.gdop,
        "n_points": int(len(pts)),
        "n_visible": int(proj.n_visible),
        "n_used": int(d.n_used),
        "sigma_px": args.sigma_px,
        "position_sigma_m": d.position_sigma,
        "attitude_sigma_rad": d.attitude_sigma,
        "units": {"pdop": "m/px", "adop": "rad/px", "gdop": "mixed (m, rad)/px"},
    }
    if args.json:
        print(json.dumps(res))
    else:
        print(f"points   {res['n_points']} ({res['n_visible']} visible, {res['n_used']} used)")
        print_dop_lines(d)
        print(
            f"sigma    {args.sigma_px:g} px -> position {d.position_sigma:.6g} m, "
            f"attitude {np.degrees(d.attitude_sigma):.6g} deg (1-sigma, trace)"
        )
    return 0
