"""Shared CLI plumbing: the one-line error parser, camera/pose options and CSV input."""

from __future__ import annotations

import argparse
import csv
import math
import sys

import numpy as np

from ..core.sensor import PAPER_SENSOR

#: The paper's Table 1 pose.
PAPER_POSITION = (0.5, 1.0, 10.0)
PAPER_ATTITUDE_DEG = (30.0, 10.0, 25.0)


#: Input limits of the command line (docs/hostile.md, "Limits").
MAX_CSV_BYTES = 64 << 20  # POINTS.csv: 64 MiB
MAX_CSV_ROWS = 1_000_000  # points in POINTS.csv
MAX_CELL_CHARS = 1000  # characters in one CSV cell
MAX_LINE_CHARS = 3 * (MAX_CELL_CHARS + 3)  # characters in one line: three quoted cells and commas
MAX_INT = 2**31 - 1  # integer options (--width, --trials, --workers, ...)


class CliError(Exception):
    """A user error found by the CLI itself (bad file, bad option)."""


def fail(message: str, code: int = 2) -> int:
    print(message.replace("\n", " "), file=sys.stderr)
    return code


class HullnavArgumentParser(argparse.ArgumentParser):
    """argparse that reports a usage error on one line and exits 2."""

    def error(self, message: str):  # noqa: D401
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def float_list(n: int | None = None, name: str = "value"):
    """argparse type: comma-separated finite floats (exactly n when n is given)."""

    def parse(text: str):
        try:
            vals = [float(v) for v in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: expected comma-separated numbers, got {text!r}") from None
        if n is not None and len(vals) != n:
            raise argparse.ArgumentTypeError(f"{name}: expected {n} comma-separated numbers, got {text!r}")
        if not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"{name}: values must be finite, got {text!r}")
        return vals

    return parse


def positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def _short(text: str, n: int = 60) -> str:
    return repr(text if len(text) <= n else text[: n - 3] + "...")


def positive_int(text: str) -> int:
    try:
        v = int(text) if len(text) <= 30 else None
    except ValueError:
        v = None
    if v is None:
        raise argparse.ArgumentTypeError(f"expected an integer, got {_short(text)}")
    if not 0 < v <= MAX_INT:
        raise argparse.ArgumentTypeError(f"expected an integer in 1..{MAX_INT}, got {_short(text)}")
    return v


def nonneg_int(text: str) -> int:
    """argparse type: an integer in [0, 2**63) (seeds)."""
    try:
        v = int(text) if len(text) <= 30 else None
    except ValueError:
        v = None
    if v is None or not 0 <= v < 2**63:
        raise argparse.ArgumentTypeError(f"expected an integer in 0..2**63-1, got {_short(text)}")
    return v


def index_list(text: str) -> list[int]:
    try:
        vals = [int(v) for v in text.split(",") if v.strip() != ""] if len(text) <= 10 * MAX_CELL_CHARS else None
    except ValueError:
        vals = None
    if vals is None:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {_short(text)}") from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one index")
    bad = [v for v in vals if not 0 <= v < MAX_CSV_ROWS]
    if bad:
        raise argparse.ArgumentTypeError(f"indices must be rows 0..{MAX_CSV_ROWS - 1} of POINTS.csv, got {bad[0]}")
    return vals


def add_camera_pose_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("camera (default: the paper's Table 1 camera)")
    g.add_argument(
        "--focal-mm",
        type=positive_float,
        default=PAPER_SENSOR["focal_mm"],
        help=f"focal length, mm ({PAPER_SENSOR['focal_mm']:g})",
    )
    g.add_argument(
        "--pixel-um",
        type=positive_float,
        default=PAPER_SENSOR["pixel_um"],
        help=f"pixel pitch, um ({PAPER_SENSOR['pixel_um']:g})",
    )
    g.add_argument(
        "--width", type=positive_int, default=PAPER_SENSOR["width"], help=f"image width, px ({PAPER_SENSOR['width']})"
    )
    g.add_argument(
        "--height",
        type=positive_int,
        default=PAPER_SENSOR["height"],
        help=f"image height, px ({PAPER_SENSOR['height']})",
    )
    g.add_argument(
        "--camera",
        metavar="FILE",
        default=None,
        help="calibration file (OpenCV FileStorage YAML with camera_matrix, distortion_coefficients, "
        "image_width, image_height; or hullnav's JSON form); overrides the sensor options",
    )
    g.add_argument(
        "--pixels",
        choices=("centered", "opencv"),
        default="centered",
        help="pixel convention of image coordinates read or printed (centered: from the principal "
        "point; opencv: u, v from the top-left corner)",
    )
    g = p.add_argument_group("pose (default: the paper's Table 1 pose)")
    g.add_argument(
        "--position",
        type=float_list(3, "--position"),
        default=list(PAPER_POSITION),
        metavar="X,Y,Z",
        help="target origin in the camera frame, m (0.5,1,10)",
    )
    g.add_argument(
        "--attitude-deg",
        type=float_list(3, "--attitude-deg"),
        default=list(PAPER_ATTITUDE_DEG),
        metavar="PHI,THETA,PSI",
        help="the paper's Euler angles, degrees (30,10,25)",
    )
    p.add_argument("--sigma-px", type=positive_float, default=1.0, help="image noise, px (1)")


def camera_pose(args):
    from ..core.model import Camera, Pose

    if getattr(args, "camera", None):
        from ..core.camera_io import read_camera
        from ..core.errors import HullnavError

        try:
            cam = read_camera(args.camera)
        except HullnavError as exc:
            raise CliError(f"--camera: {exc}") from None
    else:
        cam = Camera.from_sensor(args.focal_mm, args.pixel_um, args.width, args.height)
    pose = Pose.from_euler(args.position, args.attitude_deg, degrees=True)
    return cam, pose


def read_points(path: str) -> np.ndarray:
    """Read POINTS.csv: header ``x,y,z`` (or ``x,y``: a planar target, z = 0), metres."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_CSV_BYTES + 1)  # bounded: /dev/zero and endless pipes stop here
    except FileNotFoundError:
        raise CliError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise CliError(f"{path}: is a directory") from None
    except PermissionError:
        raise CliError(f"{path}: permission denied") from None
    if len(raw) > MAX_CSV_BYTES:
        raise CliError(f"{path}: larger than {MAX_CSV_BYTES >> 20} MiB, the limit for POINTS.csv")
    if b"\x00" in raw:
        raise CliError(f"{path}: not a text CSV file (contains NUL bytes)")
    if raw.count(b"\n") > MAX_CSV_ROWS + 1:
        raise CliError(f"{path}: more than {MAX_CSV_ROWS} rows, the limit for POINTS.csv")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise CliError(f"{path}: not a text CSV file (not UTF-8)") from None
    nlines = raw.count(b"\n") + 1
    del raw
    # Streamed, one line at a time, each checked as it is read: memory stays a small multiple of the
    # file's size whatever its shape (a single row of 20 million cells once took 1.9 GB).  A line
    # longer than three quoted cells is refused before the csv module splits it.

    def lines():
        pos, i, size = 0, 0, len(text)
        while pos < size:
            i += 1
            end = text.find("\n", pos)
            end = size if end < 0 else end + 1
            if end - pos > MAX_LINE_CHARS + 2:
                raise CliError(
                    f"{path}: line {i}: longer than {MAX_LINE_CHARS} characters "
                    f"(at most 3 cells of {MAX_CELL_CHARS} characters)"
                )
            yield text[pos:end]
            pos = end

    data = np.zeros((nlines, 3))
    ncol = 0
    n = 0
    try:
        reader = csv.reader(lines())
        for row in reader:
            if not row or not any(c.strip() for c in row):
                continue
            i = reader.line_num
            if not ncol:
                header = [c.strip().lower() for c in row]
                if header not in (["x", "y", "z"], ["x", "y"]):
                    raise CliError(f"{path}: header must be 'x,y,z' or 'x,y', got {','.join(row)[:200]!r}")
                ncol = len(header)
                continue
            if len(row) != ncol:
                raise CliError(f"{path}: line {i}: expected {ncol} values, got {len(row)}")
            for j, cell in enumerate(row):
                if len(cell) > MAX_CELL_CHARS:
                    raise CliError(f"{path}: line {i}: a cell is longer than {MAX_CELL_CHARS} characters")
                try:
                    v = float(cell)
                except ValueError:
                    raise CliError(f"{path}: line {i}: not a number: {cell.strip()!r}") from None
                if not math.isfinite(v):
                    raise CliError(f"{path}: line {i}: value is not finite: {cell.strip()!r}")
                data[n, j] = v
            n += 1
    except csv.Error as exc:
        if "field larger" in str(exc):
            raise CliError(f"{path}: a cell is longer than {MAX_CELL_CHARS} characters") from None
        raise CliError(f"{path}: not a valid CSV file ({exc})") from None
    if not ncol:
        raise CliError(f"{path}: empty file (expected a header x,y,z or x,y)")
    data = data[:n].copy()
    if len(data) == 0:
        raise CliError(f"{path}: no points after the header")
    return data


def visible_points(cam, pose, pts):
    """Indices of the visible points; points behind the camera are an error."""
    from ..core.model import BEHIND_CAMERA, project

    proj = project(cam, pose, pts)
    behind = np.flatnonzero(proj.status == BEHIND_CAMERA)
    if behind.size:
        raise CliError(
            f"{behind.size} point(s) behind the camera (first: row {behind[0]}); check --position/--attitude-deg"
        )
    return proj


def print_dop_lines(d) -> None:
    """The PDOP / ADOP / GDOP lines of the human-readable output (anything with .pdop .adop .gdop)."""
    print(f"PDOP     {d.pdop:.6g} m/px")
    print(f"ADOP     {d.adop:.6g} rad/px  ({np.degrees(d.adop):.6g} deg/px)")
    print(f"GDOP     {d.gdop:.6g}")
