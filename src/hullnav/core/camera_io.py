"""Camera calibration files: OpenCV's FileStorage YAML and a small JSON form.

OpenCV YAML (what ``cv::FileStorage`` / ``cv2.FileStorage`` write, e.g. OpenCV's calibration sample)::

    %YAML:1.0
    ---
    image_width: 640
    image_height: 480
    camera_matrix: !!opencv-matrix
       rows: 3
       cols: 3
       dt: d
       data: [ 5.36e+02, 0., 3.42e+02, 0., 5.36e+02, 2.35e+02, 0., 0., 1. ]
    distortion_coefficients: !!opencv-matrix
       rows: 1
       cols: 5
       dt: d
       data: [ -2.65e-01, -4.67e-02, 1.83e-03, -3.15e-04, 2.52e-01 ]

JSON::

    {"K": [[fx, s, cx], [0, fy, cy], [0, 0, 1]], "dist": [k1, k2, p1, p2, k3], "image_size": [w, h]}

(``camera_matrix``/``distortion_coefficients``/``image_width``/``image_height`` are accepted in JSON
too.)  The reader needs neither OpenCV nor a YAML library: it understands the flat mapping OpenCV
writes (scalars and ``!!opencv-matrix`` nodes, block or flow style); other keys are ignored.
Bad files raise :class:`InvalidInputError` naming the file and the problem.
"""

from __future__ import annotations

import json
import os
import re

import numpy as np

from .errors import HullnavError, InvalidInputError
from .model import Camera

__all__ = ["read_camera", "write_camera", "camera_from_dict", "camera_to_dict"]


def camera_to_dict(camera: Camera) -> dict:
    K, dist, (w, h) = camera.to_opencv()
    return {"K": np.asarray(K).tolist(), "dist": np.asarray(dist).tolist(), "image_size": [float(w), float(h)]}


def camera_from_dict(d: dict, where: str = "camera") -> Camera:
    if not isinstance(d, dict):
        raise InvalidInputError(f"{where}: expected a mapping with K, dist, image_size")
    K = d.get("K", d.get("camera_matrix"))
    dist = d.get("dist", d.get("distortion_coefficients"))
    size = d.get("image_size")
    if size is None and "image_width" in d and "image_height" in d:
        size = (d["image_width"], d["image_height"])
    if K is None:
        raise InvalidInputError(f"{where}: no camera matrix (K or camera_matrix)")
    if size is None:
        raise InvalidInputError(f"{where}: no image size (image_size or image_width/image_height)")
    try:
        K = np.asarray(K, dtype=np.float64)
        if K.shape == (9,):
            K = K.reshape(3, 3)
        if dist is not None:
            dist = np.asarray(dist, dtype=np.float64).ravel().tolist()
        size = [float(v) for v in size]
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{where}: not numeric ({exc})") from None
    try:
        return Camera.from_opencv(K.tolist(), dist, size)
    except HullnavError as exc:
        raise InvalidInputError(f"{where}: {exc}") from None


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?\.?(?:inf|nan)"


def _parse_opencv_yaml(text: str, where: str) -> dict:
    """The flat mapping of an OpenCV FileStorage YAML file: scalars and !!opencv-matrix nodes."""
    out: dict = {}
    lines = text.splitlines()
    i = 0
    top = re.compile(r"^([A-Za-z_][\w]*)\s*:\s*(.*)$")
    while i < len(lines):
        line = lines[i].split("#", 1)[0].rstrip() if not lines[i].startswith("%") else ""
        i += 1
        m = top.match(line)
        if not m:
            continue
        key, rest = m.group(1), m.group(2).strip()
        if rest.startswith("!!opencv-matrix") or (rest == "" and i < len(lines) and "rows" in lines[i]):
            body = rest[len("!!opencv-matrix") :] if rest.startswith("!!opencv-matrix") else ""
            # gather the node: flow style {...} or indented block lines
            while i < len(lines) and (lines[i].startswith((" ", "\t")) or body.count("[") > body.count("]")):
                body += "\n" + lines[i]
                i += 1
            mr = re.search(r"rows\s*:\s*(\d+)", body)
            mc = re.search(r"cols\s*:\s*(\d+)", body)
            md = re.search(r"data\s*:\s*\[(.*?)\]", body, re.S)
            if not (mr and mc and md):
                raise InvalidInputError(f"{where}: {key}: an opencv-matrix needs rows, cols and data")
            vals = [float(v) for v in re.findall(_NUM, md.group(1))]
            r, c = int(mr.group(1)), int(mc.group(1))
            if len(vals) != r * c:
                raise InvalidInputError(f"{where}: {key}: {r}x{c} matrix with {len(vals)} values")
            out[key] = np.asarray(vals).reshape(r, c)
        elif rest:
            v = rest.strip("\"'")
            try:
                out[key] = float(v) if re.fullmatch(_NUM, v) else v
            except ValueError:
                out[key] = v
    return out


def read_camera(path) -> Camera:
    """Read a camera from an OpenCV FileStorage YAML file or the JSON form.

    Parameters
    ----------
    path : str or os.PathLike
        The file; YAML or JSON is told by its content, not its name.

    Returns
    -------
    Camera
        The camera the file describes.

    Raises
    ------
    InvalidInputError
        A missing or unreadable file, OpenCV XML, no camera matrix or image size, or values that
        do not make a camera; the message names the file.
    """
    where = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise InvalidInputError(f"{where}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"{where}: cannot read ({exc})") from None
    s = text.lstrip()
    if s.startswith("{"):
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InvalidInputError(f"{where}: not valid JSON ({exc})") from None
        return camera_from_dict(d, where)
    if s.startswith("<?xml") or s.startswith("<opencv_storage"):
        raise InvalidInputError(f"{where}: OpenCV XML storage is not supported; write YAML or JSON")
    d = _parse_opencv_yaml(text, where)
    if "camera_matrix" not in d:
        raise InvalidInputError(f"{where}: no camera_matrix (expected OpenCV FileStorage YAML or JSON)")
    return camera_from_dict(d, where)


def _yaml_matrix(name: str, a: np.ndarray) -> str:
    a = np.atleast_2d(a)
    data = ", ".join(repr(float(v)) for v in a.ravel())
    return f"{name}: !!opencv-matrix\n   rows: {a.shape[0]}\n   cols: {a.shape[1]}\n   dt: d\n   data: [ {data} ]\n"


def write_camera(camera: Camera, path, format: str | None = None) -> None:
    """Write a camera as OpenCV FileStorage YAML or as JSON.

    Parameters
    ----------
    camera : Camera
        The camera to write.
    path : str or os.PathLike
        The file (overwritten).
    format : {"yaml", "json"}, optional
        Default: "json" for a name ending in .json, else "yaml".

    Returns
    -------
    None
        The file is written.

    Raises
    ------
    InvalidInputError
        `camera` not a :class:`Camera`, or an unknown `format`.
    """
    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    where = os.fspath(path)
    fmt = format or ("json" if where.lower().endswith(".json") else "yaml")
    if fmt not in ("yaml", "json"):
        raise InvalidInputError(f"format must be 'yaml' or 'json', got {format!r}")
    K, dist, (w, h) = camera.to_opencv()
    if fmt == "json":
        text = json.dumps(camera_to_dict(camera), indent=2) + "\n"
    else:
        text = (
            "%YAML:1.0\n---\n" + f"image_width: {int(w) if float(w).is_integer() else w}\n"
            f"image_height: {int(h) if float(h).is_integer() else h}\n"
            + _yaml_matrix("camera_matrix", np.asarray(K))
            + _yaml_matrix("distortion_coefficients", np.asarray(dist).reshape(1, -1))
        )
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
