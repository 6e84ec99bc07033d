"""``hullnav demo``: from a rendered image to a pose (features, outlier rejection, selection, estimation)."""

from __future__ import annotations

import json
from pathlib import Path

from .common import THRESHOLD_PX, CliError, _g, attitude_deg, integer, number, position_m, seed_int, threshold_px

#: The plate's width, m: from a coin to a building.
PLATE_M = (1e-2, 1e2)


def add_parser(sub) -> None:
    from ..studies.demo import DemoConfig

    d = DemoConfig()
    p = sub.add_parser(
        "demo",
        help="image-to-pose demo on a rendered textured plate (needs the vision extra)",
        description="Render a textured 1 m plate through the camera model, match ORB/SIFT features "
        "against the flat texture, reject outliers (RANSAC), select, estimate the pose; "
        "writes demo.png and demo.json. Needs: pip install 'hullnav[vision]'.",
    )
    p.add_argument("--out", default="out/demo", help="output folder (out/demo)")
    p.add_argument(
        "--position",
        type=position_m,
        default=list(d.position),
        metavar="X,Y,Z",
        help="plate centre in the camera frame, m (0.2,-0.1,2.5; Z > 0)",
    )
    p.add_argument(
        "--attitude-deg",
        type=attitude_deg,
        default=list(d.attitude_deg),
        metavar="PHI,THETA,PSI",
        help="the paper's Euler angles, degrees (20,-15,10)",
    )
    p.add_argument(
        "--plate-m",
        type=number(*PLATE_M, unit="m"),
        default=d.plate_m,
        help=f"plate width, m (1; {_g(PLATE_M[0])}..{_g(PLATE_M[1])})",
    )
    from ..image.vision import TEXTURES

    p.add_argument("--texture", choices=TEXTURES, default=d.texture, help="scikit-image sample image (astronaut)")
    p.add_argument("--detector", choices=("orb", "sift"), default=d.detector)
    p.add_argument("--method", default=d.method, help="selection method (hull)")
    p.add_argument(
        "--k",
        type=integer(4, d.n_features, "the features the demo detects"),
        default=None,
        help=f"points to select (default: the hull size; 4..{d.n_features})",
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
    from ..studies.demo import DemoConfig, run_demo

    if args.method not in methods():
        raise CliError(f"--method: unknown method {args.method!r}; choose from {', '.join(sorted(methods()))}")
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
