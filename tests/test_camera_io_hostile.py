"""Hostile camera files (issue #22): the one strict reader behind ``hullnav.read_camera`` and
``--camera``.  Table-driven: each bad file and a fragment of the message it must get (an
``InvalidInputError`` naming the file, the key or line, and the reason); round trips through files
written by ``cv2.FileStorage`` (YAML and JSON) and by ``write_camera``; the size, depth and time
limits, with generous bounds (the measured figures are in docs/hostile.md, "Camera files")."""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest

import hullnav
from hullnav import Camera, InvalidInputError
from hullnav.cli import main
from hullnav.core import camera_io
from hullnav.core.camera_io import MAX_CAMERA_FILE_BYTES, read_camera, write_camera

K = np.array([[536.07, 0.0, 342.37], [0.0, 536.02, 235.54], [0.0, 0.0, 1.0]])
DIST = np.array([-0.2651, -0.0467, 0.00183, -0.000315, 0.2523])
SIZE = (640, 480)


def _mat(name, rows, cols, data, dt="d", tag="!!opencv-matrix"):
    return f"{name}: {tag}\n   rows: {rows}\n   cols: {cols}\n   dt: {dt}\n   data: [ {data} ]\n"


KDATA = "536.07, 0., 342.37, 0., 536.02, 235.54, 0., 0., 1."
DDATA = "-0.2651, -0.0467, 0.00183, -0.000315, 0.2523"
HEAD = "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"


def yaml(k=KDATA, d=DDATA, head=HEAD, kr=3, kc=3, dc=5, extra=""):
    return head + _mat("camera_matrix", kr, kc, k) + _mat("distortion_coefficients", 1, dc, d) + extra


GOOD_YAML = yaml()


def cvjson(k="536.07, 0.0, 342.37, 0.0, 536.02, 235.54, 0.0, 0.0, 1.0", d=DDATA, extra=""):
    """JSON as cv2.FileStorage writes it."""
    return (
        '{\n    "image_width": 640,\n    "image_height": 480,\n'
        '    "camera_matrix": {"type_id": "opencv-matrix", "rows": 3, "cols": 3, "dt": "d",\n'
        f'        "data": [ {k} ]\n    }},\n'
        '    "distortion_coefficients": {"type_id": "opencv-matrix", "rows": 1, "cols": 5, "dt": "d",\n'
        f'        "data": [ {d} ] }}{extra}\n}}\n'
    )


def simple(**kw):
    d = {"K": K.tolist(), "dist": DIST.tolist(), "image_size": list(SIZE)}
    d.update(kw)
    return json.dumps({k: v for k, v in d.items() if v is not ...})


def raw(
    text_k="[[536.07, 0, 342.37], [0, 536.02, 235.54], [0, 0, 1]]",
    dist="[-0.2651, -0.0467, 0.00183, -0.000315, 0.2523]",
    size="[640, 480]",
):
    return f'{{"K": {text_k}, "dist": {dist}, "image_size": {size}}}'


LAUGHS = (
    '%YAML:1.0\n---\na: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n'
    + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)},*{chr(97 + i)}]\n"
        for i in range(8)
    )
    + GOOD_YAML.split("---\n", 1)[1]
)

# (name, file content, message fragment)
HOSTILE = [
    # numbers
    (
        "trailing garbage in data",
        yaml(k=KDATA.replace("536.07", "5.36e+02x", 1)),
        "camera_matrix.data[0]: not a number",
    ),
    ("garbage token in data", yaml(d=DDATA.replace("0.00183", "garbage")), "distortion_coefficients.data[2]"),
    ("a list inside data", yaml(d=DDATA.replace("0.00183", "[1]")), "distortion_coefficients.data[2]"),
    ("YAML .Nan in K", yaml(k=KDATA.replace("342.37", ".Nan")), "must be finite"),
    ("YAML .Inf in dist", yaml(d=DDATA.replace("0.2523", "-.Inf")), "must be finite"),
    ("JSON .Nan (as cv2 writes)", cvjson(k="536.07, 0.0, .Nan, 0.0, 536.02, 235.54, 0.0, 0.0, 1.0"), "must be finite"),
    ("JSON NaN (Python json)", raw(dist="[NaN, 0, 0, 0]"), "must be finite"),
    ("JSON Infinity", raw(dist="[Infinity, 0, 0, 0]"), "must be finite"),
    ("1e400 overflows", raw(dist="[1e400, 0, 0, 0]"), "must be finite"),
    ("400-digit integer", raw(size="[" + "9" * 400 + ", 480]"), "characters"),
    ("400-digit integer in K", yaml(k=KDATA.replace("342.37", "1" * 400)), "camera_matrix.data[2]"),
    ("distortion 1e300", raw(dist="[1e300, 0, 0, 0, 0]"), "dist[0]: 1e+300 is out of range"),
    ("distortion 2e4", yaml(d=DDATA.replace("-0.0467", "2e4")), "distortion_coefficients[1]"),
    ("K entry 1e300", raw(text_k="[[1e300, 0, 320], [0, 500, 240], [0, 0, 1]]"), "K[0][0]"),
    ("boolean in K", raw(text_k="[[true, 0, 320], [0, 500, 240], [0, 0, 1]]"), "K[0][0]: a boolean"),
    ("boolean image size", raw(size="[true, true]"), "image_size[0]: a boolean"),
    ("string image size", raw(size='"64"'), "image_size: a single value"),
    ("strings in image size", raw(size='["640", "480"]'), "image_size[0]: a string"),
    ("string in K", raw(text_k='[["536", 0, 320], [0, 500, 240], [0, 0, 1]]'), "K[0][0]: a string"),
    ("null in dist", raw(dist="[null, 0, 0, 0]"), "dist[0]: empty"),
    ("quoted YAML number", yaml().replace("image_width: 640", 'image_width: "640"'), "image_width: a string"),
    ("YAML boolean width", yaml().replace("image_width: 640", "image_width: yes"), "image_width: a boolean"),
    ("fractional width", yaml().replace("image_width: 640", "image_width: 640.5"), "whole number"),
    ("zero height", yaml().replace("image_height: 480", "image_height: 0"), "image_height: must be in 1"),
    ("negative width", raw(size="[-640, 480]"), "image_size[0]: must be in 1"),
    ("huge width", raw(size="[4294967296, 480]"), "image_size[0]: must be in 1"),
    ("rows as float", yaml().replace("rows: 3", "rows: 3.5", 1), "camera_matrix.rows: must be a whole number"),
    ("rows as string", yaml().replace("rows: 3", 'rows: "3"', 1), "camera_matrix.rows: a string"),
    ("dt integer with fractions", yaml().replace("dt: d", "dt: i", 1), "integer type"),
    ("dt two channels", yaml().replace("dt: d", 'dt: "2d"', 1), "2-channel"),
    ("dt unknown", yaml().replace("dt: d", "dt: q", 1), "unknown element type"),
    # shapes
    ("K 3x4", yaml(k=KDATA + ", 0., 0., 0.", kc=4), "expected a 3x3 matrix, got 3x4"),
    ("K data count", yaml(k=KDATA + ", 1."), "10 values for a 3x3"),
    ("K 2x2 matrix", yaml(k="1., 0., 0., 1.", kr=2, kc=2), "expected a 3x3 matrix, got 2x2"),
    ("K flat 9 in JSON", raw(text_k="[536, 0, 320, 0, 536, 240, 0, 0, 1]"), "3x3"),
    ("K ragged", raw(text_k="[[536, 0, 320], [0, 536], [0, 0, 1]]"), "rows of different lengths"),
    ("K not a camera matrix", raw(text_k="[[536, 0, 320], [1, 536, 240], [0, 0, 1]]"), "K must be"),
    ("K negative focal length", raw(text_k="[[-536, 0, 320], [0, 536, 240], [0, 0, 1]]"), "K:"),
    ("dist (2, 4)", raw(dist="[[0, 0, 0, 0], [0, 0, 0, 0]]"), "dist: expected (n,), (1, n) or (n, 1)"),
    ("dist 3 values", raw(dist="[0, 0, 0]"), "3 coefficients"),
    ("dist 12 values", yaml(d=", ".join(["0."] * 12), dc=12), "thin-prism"),
    ("dist a mapping", raw(dist='{"a": 1}'), "dist: unexpected key 'a' in an opencv-matrix"),
    ("dist 1000 values", raw(dist="[" + ", ".join(["0"] * 1000) + "]"), "far more than a camera has"),
    ("image_size 3 values", raw(size="[640, 480, 3]"), "image_size: expected [width, height]"),
    ("image_size disagrees", HEAD.replace("---\n", "---\nimage_size: [ 320, 240 ]\n") + yaml(head=""), "disagrees"),
    ("only image_width", yaml().replace("image_height: 480\n", ""), "image_height: missing"),
    ("no image size", yaml(head="%YAML:1.0\n---\n"), "no image size"),
    ("no camera matrix", HEAD, "no camera_matrix"),
    (
        "K and camera_matrix",
        cvjson()[:-3] + ', "K": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n}\n',
        "K: given together with camera_matrix",
    ),
    ("unknown key in a matrix", yaml().replace("dt: d", "dt: d\n   extra: 1", 1), "unexpected key 'extra'"),
    ("matrix without data", yaml().replace("   data: [ 536.07", "   datum: [ 536.07", 1), "unexpected key 'datum'"),
    ("nd-matrix for K", yaml().replace("!!opencv-matrix", "!!opencv-nd-matrix", 1), "expected an opencv-matrix"),
    ("JSON type_id wrong", cvjson().replace("opencv-matrix", "opencv-nd-matrix", 1), "type_id"),
    # duplicates
    ("duplicate camera_matrix", GOOD_YAML + _mat("camera_matrix", 3, 3, KDATA), "duplicate key 'camera_matrix'"),
    ("duplicate rows", yaml().replace("rows: 3", "rows: 3\n   rows: 3", 1), "duplicate key 'rows'"),
    (
        "duplicate JSON key",
        '{"K": [[1,0,0],[0,1,0],[0,0,1]], "K": [[2,0,0],[0,2,0],[0,0,1]], "image_size": [4, 4]}',
        "duplicate key 'K'",
    ),
    ("duplicate key in a flow map", yaml(extra="x: { a: 1, a: 2 }\n"), "duplicate key 'a'"),
    ("a duplicate 1 MB key", ("k" * 1_000_000 + ": 1\n") * 2, "duplicate key 'kkkk"),
    # YAML features that are not FileStorage's
    ("billion laughs", LAUGHS, "anchors and aliases"),
    ("an alias", yaml(extra="x: *a\n"), "anchors and aliases"),
    ("merge key", yaml(extra="<<: {a: 1}\n"), "merge keys"),
    ("block scalar", yaml(extra="note: |\n   text\n"), "block scalars"),
    ("python tag", yaml(extra="x: !!python/object:os.system ls\n"), "unsupported tag"),
    ("two documents", GOOD_YAML + "---\n" + GOOD_YAML, "more than one YAML document"),
    ("unsupported directive", "%TAG ! tag:x\n" + GOOD_YAML, "directive"),
    ("tab indentation", yaml().replace("   rows: 3", "\trows: 3", 1), "tab"),
    ("bad indentation", yaml().replace("image_height: 480", "  image_height: 480"), "unexpected indentation"),
    ("unquoted colon", yaml(extra="note: a: b\n"), "unquoted ':'"),
    ("text after a list", yaml(k=KDATA + " ] junk ["), "unexpected text after the value"),
    ("not key: value", yaml(extra="just some words\n"), "expected 'key: value'"),
    ("a list at the top", "[ 1, 2, 3 ]\n", "a list"),
    ("OpenCV XML", '<?xml version="1.0"?>\n<opencv_storage>\n</opencv_storage>\n', "XML"),
    ("empty file", "", "empty file"),
    # JSON syntax
    ("JSON trailing comma", raw()[:-1] + ",}", "',' before '}'"),
    ("JSON unquoted key", "{K: 1}", '"key"'),
    ("JSON single quotes", "{\"K\": 'x'}", "double quotes"),
    ("JSON text after the object", raw() + " {}", "text after the end"),
    ("JSON unclosed", raw()[:-1], "never closed"),
    ("JSON bad literal", raw(dist="[tru, 0, 0, 0]"), "dist[0]: not a number: 'tru'"),
    ("JSON bad escape", '{"K\\q": 1}', "bad escape"),
    # resource limits, far below the size cap
    ("100 000 nested brackets", "a: " + "[" * 100_000 + "\n", "nested more than"),
    ("100 000 nested JSON arrays", '{"a": ' + "[" * 100_000, "nested more than"),
    ("100 000 nested maps", "{" + '"a": {' * 100_000, "nested more than"),
    ("300 000 unclosed data: [", "camera_matrix: !!opencv-matrix\n" + "   data: [\n" * 300_000, "camera_matrix.data"),
    (
        "an unclosed [ over 80 000 lines",
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ " + "1.,\n" * 80_000,
        "never closed",
    ),
    ("200 000 keys", "".join(f"k{i}: 1\n" for i in range(200_000)), "more than 20000 keys"),
    ("a 2 MB list of mixed values", "a: [" + "1, x, " * 400_000 + "]\n", "more than 20000 keys"),
    ("NUL bytes", GOOD_YAML + "\x00", "NUL"),
    ("not UTF-8", GOOD_YAML.encode() + b"\xff\xfe", "UTF-8"),
    ("lone carriage return", GOOD_YAML.replace("\n", "\r", 3), "carriage return"),
]


@pytest.mark.parametrize("name,content,fragment", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_file_refused(tmp_path, name, content, fragment):
    p = tmp_path / "cam.yml"
    if isinstance(content, bytes):
        p.write_bytes(content)
    else:
        p.write_text(content, encoding="utf-8", newline="")
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError) as ei:
        read_camera(p)
    took = time.perf_counter() - t0
    msg = str(ei.value)
    assert msg.startswith(str(p) + ": "), msg  # names the file
    assert fragment.lower() in msg.lower(), msg
    assert "\n" not in msg and len(msg) < 400, msg
    assert took < 10.0, f"{name}: {took:.2f} s (linear-time reader; measured figures in docs/hostile.md)"


# ---- paths and special files ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "path,fragment",
    [
        (None, "path must be a str or os.PathLike, got NoneType"),
        (42, "got int"),
        (True, "got bool"),
        (["cam.yml"], "got list"),
        ("", "empty"),
        ("a\x00b", "NUL"),
        ("/nonexistent/cam.yml", "no such file"),
        ("/dev/zero", "a device"),
        ("/dev/null", "a device"),
        ("/", "a directory"),
    ],
)
def test_bad_paths(path, fragment):
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError, match=None) as ei:
        read_camera(path)
    assert fragment.lower() in str(ei.value).lower(), str(ei.value)
    assert time.perf_counter() - t0 < 2.0


def test_fifo_refused_without_blocking(tmp_path):
    fifo = tmp_path / "cam.fifo"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError, match="pipe"):
        read_camera(fifo)  # no writer: a blocking open or read would hang here
    assert time.perf_counter() - t0 < 2.0


def test_too_large_refused_before_reading(tmp_path):
    big = tmp_path / "big.yml"
    with open(big, "wb") as fh:  # a sparse 200 MB file: nothing is written, only its size is set
        fh.truncate(200_000_000)
    t0 = time.perf_counter()
    with pytest.raises(InvalidInputError, match="200000000 bytes, larger than the 4 MiB limit"):
        read_camera(big)
    assert time.perf_counter() - t0 < 1.0  # measured ~0.1 ms: a stat, nothing read
    just = tmp_path / "just.yml"
    just.write_text(GOOD_YAML + "#" * (MAX_CAMERA_FILE_BYTES + 1 - len(GOOD_YAML)))
    with pytest.raises(InvalidInputError, match="limit"):
        read_camera(just)


def test_bytes_and_pathlike_paths(tmp_path):
    p = tmp_path / "cam.yml"
    p.write_text(GOOD_YAML)
    for path in (p, str(p), os.fsencode(p)):
        assert read_camera(path).to_opencv()[2] == SIZE


# ---- good files: what OpenCV writes, what write_camera writes ---------------------------------------


def _same(cam, k=K, d=DIST, size=SIZE):
    K2, d2, s2 = cam.to_opencv()
    np.testing.assert_array_equal(K2, k)
    np.testing.assert_array_equal(d2[: len(d)], d)
    assert not np.any(d2[len(d) :])
    assert s2 == size


@pytest.mark.parametrize("ext", ["yml", "yaml", "json"])
@pytest.mark.parametrize(
    "dist",
    [DIST.reshape(1, 5), DIST.reshape(5, 1), DIST[:4].reshape(1, 4), np.r_[DIST, 0.01, -0.02, 0.03].reshape(1, 8)],
    ids=["1x5", "5x1", "1x4", "1x8"],
)
def test_files_written_by_cv2_filestorage(tmp_path, ext, dist):
    cv2 = pytest.importorskip("cv2")
    p = tmp_path / f"cam.{ext}"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("calibration_time", "Fri 18 Dec 2026 01:00:00 UTC")
    fs.writeComment("a comment (JSON: //, YAML: #)")
    fs.write("image_width", SIZE[0])
    fs.write("image_height", SIZE[1])
    fs.write("flags", 14)
    fs.write("camera_matrix", K)
    fs.write("distortion_coefficients", dist)
    fs.write("avg_reprojection_error", 0.18)
    fs.write("per_view_reprojection_errors", np.array([[0.1], [np.nan], [np.inf]]))  # ignored keys may hold anything
    fs.write("extrinsic_parameters", np.random.default_rng(0).normal(size=(13, 6)))
    fs.write("image_points", np.zeros((2, 54, 2), np.float32))
    fs.startWriteStruct("nested", cv2.FileNode_SEQ)
    fs.write("", 1)
    fs.write("", "two words")
    fs.startWriteStruct("", cv2.FileNode_MAP | cv2.FileNode_FLOW)
    fs.write("a", 1.5)
    fs.write("b", "x y")
    fs.endWriteStruct()
    fs.startWriteStruct("", cv2.FileNode_MAP)
    fs.write("m", np.eye(2))
    fs.endWriteStruct()
    fs.endWriteStruct()
    fs.release()
    _same(read_camera(p), d=dist.ravel())


@pytest.mark.parametrize("ext", ["yml", "json"])
def test_cv2_float32_and_integer_matrices(tmp_path, ext):
    cv2 = pytest.importorskip("cv2")
    p = tmp_path / f"cam.{ext}"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 64)
    fs.write("image_height", 48)
    fs.write("camera_matrix", np.array([[50, 0, 32], [0, 50, 24], [0, 0, 1]], np.int32))
    fs.write("distortion_coefficients", np.array([[0.125, -0.5, 0.0, 0.0, 0.25]], np.float32))
    fs.release()
    cam = read_camera(p)
    _same(
        cam, k=np.array([[50.0, 0, 32], [0, 50, 24], [0, 0, 1]]), d=np.array([0.125, -0.5, 0, 0, 0.25]), size=(64, 48)
    )


@pytest.mark.parametrize("ext", ["yml", "json"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_cv2_nan_and_inf_must_be_finite(tmp_path, ext, bad):
    cv2 = pytest.importorskip("cv2")
    p = tmp_path / f"cam.{ext}"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 640)
    fs.write("image_height", 480)
    k = K.copy()
    k[0, 2] = bad
    fs.write("camera_matrix", k)
    fs.release()
    with pytest.raises(InvalidInputError, match=r"camera_matrix\.data\[2\]: must be finite"):
        read_camera(p)


@pytest.mark.parametrize("name", ["cam.yml", "cam.json", "cam.txt"])
@pytest.mark.parametrize("rational", [False, True])
def test_write_camera_round_trip(tmp_path, name, rational):
    d = np.r_[DIST, 0.01, -0.02, 0.03] if rational else DIST
    cam = Camera.from_opencv(K, d, SIZE)
    p = tmp_path / name
    write_camera(cam, p)
    _same(read_camera(p), d=d)
    cv2 = pytest.importorskip("cv2")
    fs = cv2.FileStorage(
        str(p), cv2.FILE_STORAGE_READ | (cv2.FILE_STORAGE_FORMAT_JSON if name.endswith(".json") else 0)
    )
    if not name.endswith(".json"):  # hullnav's JSON is its own simple form; the YAML is OpenCV's
        np.testing.assert_array_equal(fs.getNode("camera_matrix").mat(), K)
        np.testing.assert_array_equal(fs.getNode("distortion_coefficients").mat().ravel(), d)
        assert fs.getNode("image_width").real() == SIZE[0]
    fs.release()


def test_simple_json_forms(tmp_path):
    p = tmp_path / "cam.json"
    for text in (
        simple(),
        simple(dist=...),  # no distortion
        simple(dist=None),
        simple(dist=[]),
        simple(dist=[DIST.tolist()]),  # as cv2.calibrateCamera returns it, (1, 5)
        simple(dist=[[v] for v in DIST]),
        simple(image_size=[640.0, 480.0]),
        json.dumps(
            {
                "camera_matrix": K.tolist(),
                "distortion_coefficients": DIST.tolist(),
                "image_width": 640,
                "image_height": 480,
            }
        ),
    ):
        p.write_text(text)
        cam = read_camera(p)
        assert cam.to_opencv()[2] == SIZE
        np.testing.assert_array_equal(cam.K, K)


def test_yaml_variants(tmp_path):
    p = tmp_path / "cam.yml"
    for text in (
        GOOD_YAML,
        GOOD_YAML.replace("%YAML:1.0", "%YAML 1.2"),  # OpenCV 5's header
        GOOD_YAML.split("---\n", 1)[1],  # no header at all
        GOOD_YAML.replace("\n", "\r\n"),  # Windows line ends
        "\ufeff" + GOOD_YAML,  # a byte-order mark
        GOOD_YAML.replace("camera_matrix: !!opencv-matrix", "camera_matrix:"),  # an untagged matrix node
        GOOD_YAML.replace("data: [ 536.07, 0., 342.37,", "data: [ 536.07, 0., 342.37, # a comment\n      "),
        GOOD_YAML + "# trailing comment\n\n",
        HEAD.replace("image_width: 640\nimage_height: 480\n", "image_size: [ 640, 480 ]\n")
        + GOOD_YAML.split("480\n", 1)[1],
        GOOD_YAML.replace(
            "image_width: 640",
            'image_width: 640 # px\nname: "left camera: #1"\nnote: a plain text\ntag: a#b  # a comment',
        ),
        GOOD_YAML + "map: { a:1.5, b:x y, c: \"#1\" }\nseq: [ a#b, c d # comment\n   , 'it''s' ]\n",
    ):
        p.write_text(text, newline="")
        _same(read_camera(p))


def test_write_camera_errors(tmp_path):
    cam = Camera.from_opencv(K, DIST, SIZE)
    with pytest.raises(InvalidInputError, match="no such folder"):
        write_camera(cam, tmp_path / "missing" / "cam.yml")
    with pytest.raises(InvalidInputError, match="directory"):
        write_camera(cam, tmp_path)
    with pytest.raises(InvalidInputError, match="path must be"):
        write_camera(cam, None)
    with pytest.raises(InvalidInputError, match="format"):
        write_camera(cam, tmp_path / "c.yml", format="xml")
    with pytest.raises(InvalidInputError, match="format"):
        write_camera(cam, tmp_path / "c.yml", format=1)
    with pytest.raises(InvalidInputError, match="Camera"):
        write_camera("cam", tmp_path / "c.yml")
    odd = Camera.from_opencv(K, DIST, (640.5, 480))
    with pytest.raises(InvalidInputError, match="whole pixels"):
        write_camera(odd, tmp_path / "c.yml")
    assert not (tmp_path / "c.yml").exists()


def test_camera_from_dict_is_strict():
    assert camera_io.camera_from_dict({"K": K, "dist": DIST, "image_size": (640, 480)}).to_opencv()[2] == SIZE
    for d, fragment in (
        ({"K": K, "image_size": (True, True)}, "boolean"),
        ({"K": K, "image_size": "64"}, "image_size"),
        ({"K": K, "dist": [1e300, 0, 0, 0], "image_size": (64, 48)}, "out of range"),
        ({"K": K, "image_size": (2**2000, 48)}, "out of range"),
        ({"K": K.astype(complex), "image_size": (64, 48)}, "expected a number"),
        ([1, 2], "mapping"),
    ):
        with pytest.raises(InvalidInputError, match=fragment):
            camera_io.camera_from_dict(d)


# ---- the command line -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "content,fragment",
    [
        (cvjson(k="536.07, 0.0, .Nan, 0.0, 536.02, 235.54, 0.0, 0.0, 1.0"), "must be finite"),
        (raw(size='"64"'), "image_size"),
        ('{"K": [[1,0,0],[0,1,0],[0,0,1]], "K": [[2,0,0],[0,2,0],[0,0,1]], "image_size": [4, 4]}', "duplicate"),
        (raw(dist="[1e300, 0, 0, 0]"), "out of range"),
        ('{"a": ' + "[" * 100_000, "nested"),
    ],
)
def test_cli_camera_files(tmp_path, capsys, content, fragment):
    pts = tmp_path / "p.csv"
    pts.write_text("x,y\n0,0\n1,0\n1,1\n0,1\n0.5,0.2\n0.2,0.7\n")
    cam = tmp_path / "cam.json"
    cam.write_text(content)
    code = main(["dop", str(pts), "--camera", str(cam)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "--camera" in err and str(cam) in err and fragment in err, err


def test_cli_good_camera_file(tmp_path, capsys):
    pts = tmp_path / "p.csv"
    pts.write_text("x,y\n0,0\n1,0\n1,1\n0,1\n0.5,0.2\n0.2,0.7\n")
    cam = tmp_path / "cam.json"
    cam.write_text(cvjson())
    assert main(["dop", str(pts), "--camera", str(cam), "--position", "0,0,10"]) == 0, capsys.readouterr().err


# ---- time and memory at the size cap ----------------------------------------------------------------


def _big_valid_file(kind: str) -> str:
    """A valid camera file just under the size cap whose bulk is one ignored key."""
    room = MAX_CAMERA_FILE_BYTES - len(GOOD_YAML) - 200
    if kind == "numbers":  # the fast path: one flat list of numbers
        n = room // 4
        data = ", ".join(["0."] * n)
        return GOOD_YAML + f"image_points: !!opencv-matrix\n   rows: 1\n   cols: {n}\n   dt: d\n   data: [ {data} ]\n"
    if kind == "lines":  # blank and comment lines
        return GOOD_YAML + "#\n" * (room // 2)
    raise ValueError(kind)


@pytest.mark.parametrize("kind", ["numbers", "lines"])
def test_file_at_the_cap_is_read(tmp_path, kind):
    p = tmp_path / "cam.yml"
    text = _big_valid_file(kind)
    assert MAX_CAMERA_FILE_BYTES - 1000 < len(text) <= MAX_CAMERA_FILE_BYTES
    p.write_text(text)
    t0 = time.perf_counter()
    _same(read_camera(p))
    assert time.perf_counter() - t0 < 10.0  # measured well under 1 s (docs/hostile.md); 10 s: a loaded machine


def test_public_names():
    assert hullnav.read_camera is read_camera and hullnav.write_camera is write_camera


@pytest.mark.skipif(not os.path.exists("/proc/self/clear_refs"), reason="peak RSS reset needs Linux /proc")
def test_memory_bounded(tmp_path):
    """Peak resident memory of the biggest cases, in one child process: far below 64 MiB each."""
    import subprocess
    import sys

    files = {
        "cap numbers": _big_valid_file("numbers"),
        "cap lines": _big_valid_file("lines"),
        "300 000 unclosed": "camera_matrix: !!opencv-matrix\n" + "   data: [\n" * 300_000,
        "mixed list": "a: [" + "1, x, " * 400_000 + "]\n",
    }
    paths = []
    for i, text in enumerate(files.values()):
        p = tmp_path / f"c{i}.yml"
        p.write_text(text)
        paths.append(str(p))
    big = tmp_path / "big.yml"
    with open(big, "wb") as fh:
        fh.truncate(200_000_000)
    paths += [str(big), "/dev/zero"]
    child = (
        "import sys\n"
        "from hullnav.core.camera_io import read_camera\n"
        "from hullnav import HullnavError\n"
        "def kib(f):\n"
        "    return next(int(l.split()[1]) for l in open('/proc/self/status') if l.startswith(f))\n"
        "for p in sys.argv[1:]:\n"
        "    open('/proc/self/clear_refs', 'w').write('5')\n"
        "    base = kib('VmRSS')\n"
        "    try:\n"
        "        read_camera(p)\n"
        "    except HullnavError:\n"
        "        pass\n"
        "    print(kib('VmHWM') - base)\n"
    )
    out = subprocess.run([sys.executable, "-c", child, *paths], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    peaks = [int(v) / 1024 for v in out.stdout.split()]
    assert len(peaks) == len(paths)
    assert max(peaks) < 64, dict(zip(paths, peaks))  # measured <= 8 MiB (docs/hostile.md)
