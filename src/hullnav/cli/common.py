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

#: Ranges of the numeric options, checked at parse time (docs/cli.md, "Limits of the numeric options").
#: The counts come from the campaign limits (hullnav.campaign.config: MAX_POINTS, MAX_TRIALS,
#: MAX_EXPERIMENTS); the others are where the models stop making sense.
SIGMA_PX_RANGE = (1e-6, 1e6)  # image noise, px (= hullnav.core.model SIGMA_MIN, SIGMA_MAX)
FOCAL_MM_RANGE = (1e-2, 1e4)  # focal length, mm
PIXEL_UM_RANGE = (1e-2, 1e4)  # pixel pitch, um
MAX_IMAGE_PX = 100_000  # --width / --height
MAX_COORD_M = 1e6  # every component of --position, m
MAX_ANGLE_DEG = 360.0  # every component of --attitude-deg
RANGE_M = (1e-2, 1e6)  # a range or a size in metres (--start, --end, --target-size, --plate-m)
TIME_LIMIT_S = (1e-6, 1e6)  # --time-limit (about 11.6 days at most)
COMMIT_SECONDS = (1e-2, 86_400.0)  # --commit-seconds
THRESHOLD_PX = (1e-3, 1e4)  # RANSAC thresholds, px
MAX_SEED = 2**63 - 1  # seeds: 0..2**63-1
MAX_WORKERS = 256  # a run starts at most min(--workers, its trials, 2 x the usable cores, 256) workers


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


def _g(v: float) -> str:
    return f"{v:g}"


def float_list(n: int | None = None, name: str = "value", max_abs: float | None = None):
    """argparse type: comma-separated finite floats (exactly n when n is given; each within
    ``max_abs`` of 0 when given).  argparse names the option in front of the message."""

    def parse(text: str):
        try:
            vals = [float(v) for v in text.split(",")] if len(text) <= 10 * MAX_CELL_CHARS else None
        except ValueError:
            vals = None
        if vals is None:
            raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {_short(text)}") from None
        if n is not None and len(vals) != n:
            raise argparse.ArgumentTypeError(f"expected {n} comma-separated numbers, got {_short(text)}")
        if not all(math.isfinite(v) for v in vals):
            raise argparse.ArgumentTypeError(f"values must be finite, got {_short(text)}")
        if max_abs is not None and any(abs(v) > max_abs for v in vals):
            raise argparse.ArgumentTypeError(
                f"each value must be in [-{_g(max_abs)}, {_g(max_abs)}], got {_short(text)}"
            )
        return vals

    parse.__name__ = name  # argparse says "invalid <name> value" for other errors
    return parse


def number(lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False, unit: str = ""):
    """argparse type: a finite float in [lo, hi] (``lo_open``/``hi_open``: the bound excluded)."""
    u = f" {unit}" if unit else ""
    span = f"{'(' if lo_open else '['}{_g(lo)}, {_g(hi)}{')' if hi_open else ']'}"

    def parse(text: str) -> float:
        try:
            v = float(text) if len(text) <= 100 else None
        except ValueError:
            v = None
        if v is None:
            raise argparse.ArgumentTypeError(f"expected a number, got {_short(text)}")
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"expected a finite number in {span}{u}, got {_short(text)}")
        if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
            raise argparse.ArgumentTypeError(f"expected a number in {span}{u}, got {_short(text)}")
        return v

    parse.__name__ = "number"
    return parse


def integer(lo: int, hi: int, what: str = ""):
    """argparse type: an integer in [lo, hi] (``what`` says where the upper bound comes from)."""
    why = f" ({what})" if what else ""

    def parse(text: str) -> int:
        try:
            v = int(text) if len(text) <= 30 else None
        except ValueError:
            v = None
        if v is None:
            raise argparse.ArgumentTypeError(f"expected an integer, got {_short(text)}")
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"expected an integer in {lo}..{hi}{why}, got {_short(text)}")
        return v

    parse.__name__ = "integer"
    return parse


def positive_float(text: str) -> float:
    try:
        v = float(text) if len(text) <= 100 else None
    except ValueError:
        v = None
    if v is None:
        raise argparse.ArgumentTypeError(f"expected a number, got {_short(text)}")
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {_short(text)}")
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
    if v is None or not 0 <= v <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected an integer in 0..2**63-1, got {_short(text)}")
    return v


#: The shared option types (docs/cli.md, "Limits of the numeric options").
seed_int = nonneg_int
sigma_px = number(*SIGMA_PX_RANGE, unit="px")
seconds_limit = number(*TIME_LIMIT_S, unit="s")
commit_seconds = number(*COMMIT_SECONDS, unit="s")
metres = number(*RANGE_M, unit="m")
threshold_px = number(*THRESHOLD_PX, unit="px")
fraction = number(0.0, 1.0)
position_m = float_list(3, "position", max_abs=MAX_COORD_M)
attitude_deg = float_list(3, "attitude", max_abs=MAX_ANGLE_DEG)


def points_int(lo: int):
    """argparse type: a point count in lo..MAX_POINTS (the campaign limit)."""
    from ..campaign.config import MAX_POINTS

    return integer(lo, MAX_POINTS, "the campaign limit MAX_POINTS")


def trials_int(lo: int = 1):
    """argparse type: a trial count in lo..MAX_TRIALS (the campaign limit)."""
    from ..campaign.config import MAX_TRIALS

    return integer(lo, MAX_TRIALS, "the campaign limit MAX_TRIALS")


def worker_limit() -> int:
    """The most local worker processes a run starts: twice the usable cores (CPU-bound trials gain
    nothing from more; the factor leaves room for a trial that waits, and keeps ``--workers 2`` on a
    one-core machine), at least 2 and at most :data:`MAX_WORKERS`."""
    from ..campaign.executors import default_workers

    return max(2, min(MAX_WORKERS, 2 * default_workers()))


def workers_int(text: str) -> int:
    """argparse type of ``--workers``: an integer in 1..2**31-1, capped at once at
    :func:`worker_limit` (so every command, whatever it does with it, starts at most that many);
    the commands that know their trial count cap it further (:func:`cap_workers`)."""
    return min(positive_int(text), worker_limit())


def cap_workers(workers: int | None, trials: int) -> int:
    """The worker processes a run starts: min(``workers``, ``trials``, :func:`worker_limit`) — never
    more than it has trials or than the machine can use.  None (the default: the usable cores) is
    capped the same way."""
    if workers is None:
        from ..campaign.executors import default_workers

        workers = default_workers()
    return max(1, min(int(workers), int(trials), worker_limit()))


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


#: The sensor options, which a --camera FILE replaces (given together, they would do nothing).
SENSOR_OPTIONS = ("focal_mm", "pixel_um", "width", "height")


def add_camera_pose_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("camera (default: the paper's Table 1 camera)")
    g.add_argument(
        "--focal-mm",
        type=number(*FOCAL_MM_RANGE, unit="mm"),
        default=None,
        help=f"focal length, mm ({PAPER_SENSOR['focal_mm']:g}; {_g(FOCAL_MM_RANGE[0])}..{_g(FOCAL_MM_RANGE[1])})",
    )
    g.add_argument(
        "--pixel-um",
        type=number(*PIXEL_UM_RANGE, unit="um"),
        default=None,
        help=f"pixel pitch, um ({PAPER_SENSOR['pixel_um']:g}; {_g(PIXEL_UM_RANGE[0])}..{_g(PIXEL_UM_RANGE[1])})",
    )
    px = integer(1, MAX_IMAGE_PX)
    g.add_argument(
        "--width", type=px, default=None, help=f"image width, px ({PAPER_SENSOR['width']}; 1..{MAX_IMAGE_PX})"
    )
    g.add_argument(
        "--height", type=px, default=None, help=f"image height, px ({PAPER_SENSOR['height']}; 1..{MAX_IMAGE_PX})"
    )
    g.add_argument(
        "--camera",
        metavar="FILE",
        default=None,
        help="calibration file (OpenCV FileStorage YAML with camera_matrix, distortion_coefficients, "
        "image_width, image_height; or hullnav's JSON form); replaces the sensor options (refused together)",
    )
    # No command that takes these options reads or prints image coordinates (they read 3-D points and
    # print DOP and row indices), so a pixel convention would do nothing: refused when given.
    g.add_argument("--pixels", choices=("centered", "opencv"), default=None, help=argparse.SUPPRESS)
    g = p.add_argument_group("pose (default: the paper's Table 1 pose)")
    g.add_argument(
        "--position",
        type=position_m,
        default=list(PAPER_POSITION),
        metavar="X,Y,Z",
        help=f"target origin in the camera frame, m (0.5,1,10; each within +-{_g(MAX_COORD_M)})",
    )
    g.add_argument(
        "--attitude-deg",
        type=attitude_deg,
        default=list(PAPER_ATTITUDE_DEG),
        metavar="PHI,THETA,PSI",
        help=f"the paper's Euler angles, degrees (30,10,25; each within +-{MAX_ANGLE_DEG:g})",
    )
    p.add_argument(
        "--sigma-px",
        type=sigma_px,
        default=1.0,
        help=f"image noise, px (1; {_g(SIGMA_PX_RANGE[0])}..{_g(SIGMA_PX_RANGE[1])})",
    )


def check_camera_options(args, command: str) -> None:
    """Refuse the camera options that would do nothing (called by each command's ``run``)."""
    if getattr(args, "pixels", None) is not None:
        raise CliError(
            f"--pixels: `hullnav {command}` reads no image coordinates and prints none (only 3-D points, "
            "DOP and row indices), so a pixel convention does nothing here"
        )
    if getattr(args, "camera", None):
        given = [o for o in SENSOR_OPTIONS if getattr(args, o, None) is not None]
        if given:
            opt = "--" + given[0].replace("_", "-")
            raise CliError(f"{opt}: --camera FILE gives the whole camera, so {opt} would do nothing; drop one of them")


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
        s = {o: PAPER_SENSOR[o] if getattr(args, o, None) is None else getattr(args, o) for o in SENSOR_OPTIONS}
        cam = Camera.from_sensor(s["focal_mm"], s["pixel_um"], s["width"], s["height"])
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
