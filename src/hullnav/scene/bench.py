"""Render time per frame: ``python3 -m hullnav.scene.bench [--frames N] [--scale S]``.

Renders the Tango target with the SPEED+ camera (1920 × 1200 by default) at random attitudes,
3–40 m, random Sun directions, with and without the Earth, and prints per configuration the
median wall time and CPU time (all threads, llvmpipe's included) per frame, with the load average
before and after (the machine may be shared: say which figure you quote). The first frame (the
context, the undistortion map, the buffers) is timed separately.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from ..core.model import Pose
from .cameras import speedplus_camera
from .render import render
from .targets import tango


def _poses(n, seed, camera):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = rng.standard_normal(4)
        q /= np.linalg.norm(q)
        u = rng.uniform(0.3, 0.7) * camera.width
        v = rng.uniform(0.3, 0.7) * camera.height
        d = np.array([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0])
        out.append((Pose.from_quaternion(d / np.linalg.norm(d) * rng.uniform(3.0, 40.0), q), rng.standard_normal(3)))
    return out


def main(argv=None) -> int:
    """Run the benchmark and print the table.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0.
    """
    ap = argparse.ArgumentParser(prog="python3 -m hullnav.scene.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--scale", type=float, default=1.0, help="camera scale (1: 1920 x 1200)")
    args = ap.parse_args(argv)
    cam = speedplus_camera(scale=args.scale)
    target = tango()
    poses = _poses(args.frames, 23, cam)
    load0 = os.getloadavg()
    c0, t0 = time.process_time(), time.perf_counter()
    render(cam, poses[0][0], target, poses[0][1], earth=True)
    first = (time.perf_counter() - t0, time.process_time() - c0)
    print(f"camera {int(cam.width)} x {int(cam.height)}, {args.frames} frames a configuration, tango")
    print(f"first frame (context, undistortion map, buffers): wall {first[0]:.3f} s, CPU {first[1]:.3f} s")
    print("| configuration | median wall s/frame | median CPU s/frame | max wall |")
    print("|---|---|---|---|")
    for label, kw in [
        ("no Earth, 4x MSAA", {"earth": False}),
        ("Earth, 4x MSAA", {"earth": True}),
        ("no Earth, 1 sample", {"earth": False, "samples": 1}),
    ]:
        walls, cpus = [], []
        for i, (pose, sun) in enumerate(poses):
            c0, t0 = time.process_time(), time.perf_counter()
            render(cam, pose, target, sun, seed=i, **kw)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        print(f"| {label} | {np.median(walls):.3f} | {np.median(cpus):.3f} | {max(walls):.3f} |")
    print(
        f"load average (1, 5, 15 min) before {tuple(round(x, 2) for x in load0)}, after "
        f"{tuple(round(x, 2) for x in os.getloadavg())}; {os.cpu_count()} CPUs"
    )
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
