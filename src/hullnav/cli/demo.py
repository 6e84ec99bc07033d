"""``hullnav demo``: from a rendered image to a pose (features, outlier rejection, selection, estimation).

Two scenes: ``spacecraft`` (the default: a shipped spacecraft model rendered with exact truth through
the SPEED+ camera, ``hullnav.scene`` and ``hullnav.image.detect``; the render extra) and ``plate``
(the former demo: a textured plate through the paper's camera; the vision extra)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .common import THRESHOLD_PX, CliError, _g, attitude_deg, integer, number, position_m, seed_int, threshold_px

#: The plate's width, m: from a coin to a building.
PLATE_M = (1e-2, 1e2)


def add_parser(sub) -> None:
    from ..studies.demo import DemoConfig, SpacecraftDemoConfig

    d, sc = DemoConfig(), SpacecraftDemoConfig()
    p = sub.add_parser(
        "demo",
        help="image-to-pose demo on a rendered spacecraft (render extra) or a textured plate (vision extra)",
        description="--scene spacecraft (default): render a shipped spacecraft model with exact truth through "
        "the SPEED+ camera, detect its landmarks and ORB features around a prior pose, reject "
        "outliers, select, estimate the pose with per-point image covariances (pip install "
        "'hullnav[render]'). --scene plate: render a textured 1 m plate through the paper's camera, "
        "match ORB/SIFT features against the flat texture, reject outliers, select, estimate "
        "(pip install 'hullnav[vision]'). Writes demo.png and demo.json.",
    )
    p.add_argument("--scene", choices=("spacecraft", "plate"), default="spacecraft", help="what is rendered")
    p.add_argument("--out", default="out/demo", help="output folder (out/demo)")
    p.add_argument(
        "--position",
        type=position_m,
        default=None,
        metavar="X,Y,Z",
        help="target origin in the camera frame, m (spacecraft 0.3,-0.2,8; plate 0.2,-0.1,2.5; Z > the target's radius)",
    )
    p.add_argument(
        "--attitude-deg",
        type=attitude_deg,
        default=None,
        metavar="PHI,THETA,PSI",
        help="the paper's Euler angles, degrees (spacecraft 30,20,40; plate 20,-15,10)",
    )
    p.add_argument("--target", default=None, help=f"spacecraft scene: the shipped target ({sc.target})")
    p.add_argument(
        "--plate-m",
        type=number(*PLATE_M, unit="m"),
        default=None,
        help=f"plate scene: plate width, m (1; {_g(PLATE_M[0])}..{_g(PLATE_M[1])})",
    )
    from ..image.vision import TEXTURES

    p.add_argument(
        "--texture", choices=TEXTURES, default=None, help="plate scene: scikit-image sample image (astronaut)"
    )
    p.add_argument("--detector", choices=("orb", "sift"), default=None, help="plate scene: the feature detector (orb)")
    p.add_argument("--method", default=None, help="selection method (spacecraft exchange, plate hull)")
    p.add_argument(
        "--k",
        type=integer(4, d.n_features, "the features the demo detects"),
        default=None,
        help=f"points to select (spacecraft {sc.k}; plate: the hull size; 4..{d.n_features})",
    )
    p.add_argument(
        "--threshold-px",
        type=threshold_px,
        default=d.threshold_px,
        help=f"RANSAC threshold, px (3; {_g(THRESHOLD_PX[0])}..{_g(THRESHOLD_PX[1])})",
    )
    p.add_argument("--seed", type=seed_int, default=0, help="seed (0; 0..2**63-1)")
    p.add_argument("--json", action="store_true", help="print demo.json to stdout")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..core.select import methods

    if args.method is not None and args.method not in methods():
        raise CliError(f"--method: unknown method {args.method!r}; choose from {', '.join(sorted(methods()))}")
    if args.scene == "spacecraft":
        return run_spacecraft(args)
    if args.target is not None:
        raise CliError("--target: only the spacecraft scene has a target model (--scene spacecraft)")
    from ..studies.demo import DemoConfig, run_demo

    d = DemoConfig()
    args.position = d.position if args.position is None else args.position
    args.attitude_deg = d.attitude_deg if args.attitude_deg is None else args.attitude_deg
    args.plate_m = d.plate_m if args.plate_m is None else args.plate_m
    args.texture = args.texture or d.texture
    args.detector = args.detector or d.detector
    args.method = args.method or d.method
    radius = args.plate_m / 2 * 2**0.5  # the plate's corners
    if not args.position[2] > radius:
        raise CliError(
            f"--position: the plate must be in front of the camera: at Z = {args.position[2]:g} m the "
            f"{args.plate_m:g} m plate (radius {radius:.3g} m) reaches behind it; Z must exceed {radius:.3g} m"
        )
    cfg = DemoConfig(
        position=tuple(args.position),
        attitude_deg=tuple(args.attitude_deg),
        plate_m=args.plate_m,
        texture=args.texture,
        detector=args.detector,
        method=args.method,
        k=args.k,
        threshold_px=args.threshold_px,
        seed=args.seed,
    )
    summary, arrays = run_demo(cfg)
    from ..report.pipeline import demo_figure

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    demo_figure(arrays, summary, out / "demo.png")
    (out / "demo.json").write_text(json.dumps(summary, indent=1))
    if args.json:
        print(json.dumps(summary))
    else:
        t, e = summary["true"], summary["estimated"]
        print(
            f"features {summary['n_features']}, inliers {summary['n_inliers']}, selected {summary['n_selected']} "
            f"({summary['method']}); PDOP {summary['dop']['pdop']:.4g} m/px, ADOP {summary['dop']['adop']:.4g} rad/px"
        )
        print(
            "true      position "
            + ", ".join(f"{v:.4f}" for v in t["position"])
            + " m   attitude "
            + ", ".join(f"{v:.3f}" for v in t["attitude_deg"])
            + " deg"
        )
        print(
            "estimated position "
            + ", ".join(f"{v:.4f}" for v in e["position"])
            + " m   attitude "
            + ", ".join(f"{v:.3f}" for v in e["attitude_deg"])
            + " deg"
        )
        print(
            f"error     {summary['position_error_m']:.4f} m, {summary['attitude_error_deg']:.3f} deg "
            f"(all {summary['n_inliers']} inliers: {summary['position_error_all_inliers_m']:.4f} m, "
            f"{summary['attitude_error_all_inliers_deg']:.3f} deg)"
        )
        print(
            f"predicted {summary['predicted_position_sigma_m']:.4f} m, {summary['predicted_attitude_sigma_deg']:.3f} deg "
            f"(σ·PDOP, σ·ADOP at σ = {summary['sigma_px']:.3g} px; all inliers: "
            f"{summary['predicted_position_sigma_all_inliers_m']:.4f} m, "
            f"{summary['predicted_attitude_sigma_all_inliers_deg']:.3f} deg)"
        )
        print(f"wrote {out}/demo.png and {out}/demo.json")
    return 0


def run_spacecraft(args) -> int:
    for opt in ("plate_m", "texture", "detector"):
        if getattr(args, opt) is not None:
            name = "--" + opt.replace("_", "-")
            raise CliError(f"{name}: only the plate scene has it (--scene plate)")
    try:
        from ..scene import targets
    except ImportError as exc:
        raise CliError(f"the render extra is not installed ({exc.name}): pip install 'hullnav[render]'") from None
    from ..studies.demo import SpacecraftDemoConfig, run_spacecraft_demo

    d = SpacecraftDemoConfig()
    name = args.target or d.target
    if name not in targets.TARGETS:
        raise CliError(f"--target: unknown target {name!r} (known: {', '.join(targets.TARGETS)})")
    position = tuple(args.position) if args.position is not None else d.position
    radius = float(np.max(np.linalg.norm(targets.get(name).mesh.vertices, axis=1)))
    if not position[2] > radius:
        raise CliError(
            f"--position: the target must be in front of the camera: Z must exceed its radius {radius:.3g} m, "
            f"got {position[2]:g}"
        )
    cfg = SpacecraftDemoConfig(
        target=name,
        position=position,
        attitude_deg=tuple(args.attitude_deg) if args.attitude_deg is not None else d.attitude_deg,
        method=args.method or d.method,
        k=args.k or d.k,
        threshold_px=args.threshold_px,
        seed=args.seed,
    )
    summary, arrays = run_spacecraft_demo(cfg)
    from ..report.pipeline import spacecraft_demo_figure

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    spacecraft_demo_figure(arrays, summary, out / "demo.png")
    (out / "demo.json").write_text(json.dumps(summary, indent=1))
    if args.json:
        print(json.dumps(summary))
        return 0
    print(
        f"{summary['config']['target']}: detections {summary['n_detections']} ({summary['n_landmarks']} landmarks), "
        f"inliers {summary['n_inliers']}"
    )
    for key, label in (
        ("selected", f"{summary['method']} k={len(summary['selected']['indices'])}"),
        ("all_inliers", f"all {summary['n_inliers']}"),
    ):
        r = summary[key]
        print(
            f"{label:14s} error {1000 * r['position_error_m']:7.2f} mm {r['attitude_error_deg']:6.3f} deg   "
            f"predicted {1000 * r['predicted_position_sigma_m']:7.2f} mm {r['predicted_attitude_sigma_deg']:6.3f} deg   "
            f"NEES {r['nees']:6.2f}  Kelvins {r['score']:.4f}"
        )
    print(f"wrote {out}/demo.png and {out}/demo.json")
    return 0
