"""Camera calibration files: OpenCV's FileStorage YAML and JSON, and a small JSON form.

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

OpenCV JSON (the same written to a ``.json`` name: ``{"camera_matrix": {"type_id": "opencv-matrix",
"rows": 3, "cols": 3, "dt": "d", "data": [...]}, ...}``, with OpenCV's ``//`` comments and ``.Nan`` /
``.Inf`` spellings), and the simple JSON form::

    {"K": [[fx, s, cx], [0, fy, cy], [0, 0, 1]], "dist": [k1, k2, p1, p2, k3], "image_size": [w, h]}

The keys read: the camera matrix as ``camera_matrix`` or ``K``; the distortion as
``distortion_coefficients`` or ``dist`` (optional: none means no distortion); the image size as
``image_width`` and ``image_height`` or ``image_size`` ``[w, h]``.  Any key may hold either form (an
opencv-matrix node or nested lists).  Other keys are ignored, but the whole file must parse.

The reader is strict and bounded (docs/hostile.md, "Camera files"); it needs neither OpenCV nor a
YAML library.  It parses the subset of YAML that FileStorage writes (block mappings and sequences,
flow ``[...]`` and ``{...}``, plain and quoted scalars, ``!!opencv-*`` tags, ``#`` comments) and JSON,
in time linear in the file's size:

* at most :data:`MAX_CAMERA_FILE_BYTES` (checked on the open file before anything is read; the read is
  bounded too); regular files only (no directories, FIFOs or devices such as ``/dev/zero``); UTF-8
  text without NUL bytes;
* nesting at most :data:`MAX_DEPTH` levels, at most :data:`MAX_NODES` keys and values outside flat
  numeric lists (a ``data: [...]`` list of numbers is checked by one linear scan, any length);
* numbers: finite reals written as numbers (no booleans, strings, ``.Nan``/``.Inf``, trailing
  garbage, more than 64 characters); sizes whole numbers 1 ... 2**31 - 1; camera-matrix entries at
  most :data:`MAX_PIXEL_VALUE` in magnitude, distortion coefficients at most
  :data:`MAX_DISTORTION_COEFFICIENT`;
* exact shapes (a 3 x 3 camera matrix, 4, 5 or 8 distortion coefficients as (n,), (1, n) or (n, 1));
* duplicate keys, YAML anchors and aliases, block scalars, other tags, several documents and OpenCV
  XML are refused.

Every refusal is an :class:`InvalidInputError` that names the file, the key (or the line) and the
reason.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat

import numpy as np

from .errors import HullnavError, InvalidInputError
from .model import Camera

__all__ = [
    "read_camera",
    "write_camera",
    "camera_from_dict",
    "camera_to_dict",
    "MAX_CAMERA_FILE_BYTES",
    "MAX_DEPTH",
    "MAX_NODES",
    "MAX_DISTORTION_COEFFICIENT",
    "MAX_PIXEL_VALUE",
]

#: Largest camera file read (bytes); larger files are refused before their content is read.
MAX_CAMERA_FILE_BYTES = 4 << 20
#: Deepest nesting of mappings and lists.
MAX_DEPTH = 32
#: Most keys and values (outside flat numeric lists) in one file.
MAX_NODES = 20_000
#: Largest |coefficient| of the distortion model (k1 k2 p1 p2 k3 k4 k5 k6) accepted from a file.
MAX_DISTORTION_COEFFICIENT = 1e4
#: Largest |entry| of the camera matrix (pixels) accepted from a file.
MAX_PIXEL_VALUE = 1e10
_MAX_SIZE = 2**31 - 1
_MAX_NUMBER_CHARS = 64
_MAX_VALUES = 64  # values in a list that the camera uses (K has 9, a distortion vector at most 14)

# ---------------------------------------------------------------------------------------------- tokens
# Every pattern is possessive or atomic: no backtracking, so each match is linear in what it reads.
_NUM_BODY = r"[-+]?+(?:\d++(?:\.\d*+)?+|\.\d++)(?:[eE][-+]?+\d++)?+"
_SPECIAL = r"[-+]?+\.(?:inf|Inf|INF|nan|NaN|Nan|NAN)"
_NUMBER = re.compile(rf"(?:{_NUM_BODY})\Z")
_NONFINITE = re.compile(rf"(?:{_SPECIAL}|[-+]?+(?:nan|NaN|NAN|inf|Inf|INF|Infinity|infinity))\Z")
_INTEGER = re.compile(r"[-+]?+\d++\Z")
# a flat flow list of numbers, e.g. `[ 536.07, 0., 342.37 ]`, in one linear match
_FLAT_BODY = rf"\[\s*+(?:(?>{_NUM_BODY}|{_SPECIAL})\s*+,\s*+)*+(?:(?>{_NUM_BODY}|{_SPECIAL})\s*+)?+"
_FLAT = re.compile(_FLAT_BODY + r"\]")
_FLAT_TO_END = re.compile(_FLAT_BODY + r"\Z")  # numbers up to the end of the file: a '[' never closed
_BLANK_LINES = re.compile(r"(?:[ \t]*+(?:#[^\n]*+)?+\n)*+")
_INDENT = re.compile(r"[ \t]*+")
_LINE_START = re.compile(r"(?:[ \t]*+(?:#[^\n]*+)?+\n)*+( *+)")  # blank lines, then the next line's indentation
_KEY = re.compile(r"(?:\"((?:[^\"\\\n]|\\.)*+)\"|([A-Za-z_][A-Za-z0-9_.\-]*+))[ \t]*+:(?=[ \t\n]|\Z)")
_FLOW_KEY = re.compile(r"(?:\"((?:[^\"\\\n]|\\.)*+)\"|'((?:[^'\n]|'')*+)'|([A-Za-z_][A-Za-z0-9_.\-]*+))[ \t]*+:")
_DQ = re.compile(r"\"(?:[^\"\\\n]|\\.)*+\"")
_SQ = re.compile(r"'(?:[^'\n]|'')*+'")
_TAG = re.compile(r"!!?[A-Za-z0-9_.\-]++")
_LINE_REST = re.compile(r"[ \t]*+(?:#[^\n]*+)?+(?:\n|\Z)")
# plain scalars: a '#' after a space starts a comment, elsewhere it is text (YAML 1.2)
_BLOCK_PLAIN = re.compile(r"\S(?:\S|[ \t]++(?=[^\s#]))*+")
_FLOW_PLAIN = re.compile(r"[^\s,\[\]{}#\"'](?:[^\s,\[\]{}]|[ \t]++(?=[^\s,\[\]{}#]))*+")
_JSON_PLAIN = re.compile(r"[A-Za-z0-9.+\-]++")
_WS_YAML = re.compile(r"(?:\s++|#[^\n]*+)*+")
_WS_JSON = re.compile(r"(?:\s++|//[^\n]*+)*+")
_YAML_DIRECTIVE = re.compile(r"%YAML[: ]1\.\d[ \t]*+(?:#[^\n]*+)?+(?:\n|\Z)")
_BOOLEANS = {"true", "false", "True", "False", "TRUE", "FALSE", "yes", "no", "Yes", "No", "on", "off", "On", "Off"}
_NULLS = {"", "~", "null", "Null", "NULL"}
_MATRIX_TAGS = ("!!opencv-matrix", "!opencv-matrix")


class _Scalar:
    __slots__ = ("text", "quoted", "pos")

    def __init__(self, text: str, quoted: bool, pos: int):
        self.text, self.quoted, self.pos = text, quoted, pos


class _Seq:
    """A list: `items` (parsed nodes), or `span` (start, end) of a flat list of numbers, read lazily."""

    __slots__ = ("items", "span", "pos", "tag")

    def __init__(self, items, span, pos: int):
        self.items, self.span, self.pos, self.tag = items, span, pos, None


class _Map:
    __slots__ = ("items", "pos", "tag")

    def __init__(self, items: dict, pos: int):
        self.items, self.pos, self.tag = items, pos, None


class _Parser:
    """One pass over the text; every step consumes input, so the work is linear in its size."""

    def __init__(self, text: str, where: str):
        self.text, self.where, self.pos, self.nodes = text, where, 0, 0
        self.json = False
        self.path: list[str] = []

    # ----------------------------------------------------------------------------------- errors
    def fail(self, reason: str, pos: int | None = None):
        p = self.pos if pos is None else pos
        line = self.text.count("\n", 0, min(p, len(self.text))) + 1
        inside = f", in {_path_text(self.path)}" if self.path else ""
        raise InvalidInputError(f"{self.where}: line {line}{inside}: {reason}")

    def count(self):
        self.nodes += 1
        if self.nodes > MAX_NODES:
            self.fail(f"more than {MAX_NODES} keys and values (the limit for camera files)")

    def check_depth(self, depth: int):
        if depth > MAX_DEPTH:
            self.fail(f"nested more than {MAX_DEPTH} levels deep (the limit for camera files)")

    # ----------------------------------------------------------------------------------- document
    def document(self) -> _Map:
        t = self.text
        self.skip_flow_ws(json_style=True)
        if self.pos < len(t) and t[self.pos] == "{":
            self.json = True
            node = self.flow(1)
            self.skip_flow_ws()
            if self.pos != len(t):
                self.fail("text after the end of the JSON object")
            return node
        if t.startswith("<", self.pos):
            self.fail("OpenCV XML storage is not supported; write YAML or JSON")
        self.pos = 0
        self.pos = _BLANK_LINES.match(t, self.pos).end()
        if t.startswith("%", self.pos):
            m = _YAML_DIRECTIVE.match(t, self.pos)
            if not m:
                self.fail("unsupported directive (only %YAML:1.x)")
            self.pos = _BLANK_LINES.match(t, m.end()).end()
        if t.startswith("---", self.pos) and (len(t) == self.pos + 3 or t[self.pos + 3] in " \t\n"):
            self.pos += 3
            self.line_end()
        self.pos = _BLANK_LINES.match(t, self.pos).end()
        if self.at_end():
            self.fail("empty file: no camera_matrix")
        if t[self.pos] in " \t":
            self.fail("the top-level keys must start in the first column")
        if t[self.pos] in "[":
            self.fail("the file holds a list, expected a mapping with camera_matrix")
        node = self.block_map(0, 1)
        self.pos = _BLANK_LINES.match(t, self.pos).end()
        if not self.at_end():
            self.fail("unexpected text (a second document or a line out of place)")
        return node

    def at_end(self) -> bool:
        return _LINE_REST.fullmatch(self.text, self.pos) is not None or self.pos >= len(self.text)

    def line_end(self):
        m = _LINE_REST.match(self.text, self.pos)
        if not m:
            self.fail("unexpected text after the value")
        self.pos = m.end()

    # ----------------------------------------------------------------------------------- block style
    def next_line(self) -> int | None:
        """Skip blank and comment lines; the indentation of the next line (self.pos at its start), or None at the end."""
        t = self.text
        m = _LINE_START.match(t, self.pos)
        self.pos = m.start(1)
        p = m.end()
        if p >= len(t) or t[p] == "#":  # the end (perhaps a last comment line without a newline)
            return None
        if t[p] == "\t":
            if _LINE_REST.fullmatch(t, p):
                return None
            self.fail("a tab in the indentation (YAML indents with spaces)", p)
        return p - self.pos

    def block_map(self, indent: int, depth: int) -> _Map:
        self.check_depth(depth)
        t, items, start = self.text, {}, self.pos
        path = self.path
        while True:
            ind = self.next_line()
            if ind is None or ind < indent:
                break
            p = self.pos + ind
            if ind > indent:
                self.fail("unexpected indentation", p)
            if indent == 0 and (t.startswith("---", p) or t.startswith("...", p)):
                self.fail("more than one YAML document", p)
            m = _KEY.match(t, p)
            if not m:
                if t.startswith("-", p):
                    self.fail("a list item where a key was expected", p)
                if t[p] in "&*<?":
                    self.fail("YAML anchors, aliases, merge keys and complex keys are not supported", p)
                self.fail("expected 'key: value'", p)
            key = self.decode_dq(m.group(1), p) if m.group(1) is not None else m.group(2)
            self.count()
            if key in items:
                self.fail(f"duplicate key {_short(key)}", p)
            self.pos = m.end()
            path.append(key)
            items[key] = self.block_value(indent, depth + 1)
            path.pop()
        return _Map(items, start)

    def block_seq(self, indent: int, depth: int) -> _Seq:
        self.check_depth(depth)
        t, items, start = self.text, [], self.pos
        while True:
            ind = self.next_line()
            if ind is None or ind < indent:
                break
            p = self.pos + ind
            if ind > indent:
                self.fail("unexpected indentation", p)
            if not (t.startswith("-", p) and (p + 1 == len(t) or t[p + 1] in " \t\n")):
                self.fail("expected a list item '- value'", p)
            self.count()
            self.pos = p + 1
            self.path.append(f"[{len(items)}]")
            items.append(self.block_value(indent, depth + 1))
            self.path.pop()
        return _Seq(items, None, start)

    def block_value(self, indent: int, depth: int):
        """The value after `key:` or `-` on this line, or the block nested below it."""
        self.check_depth(depth)
        t = self.text
        self.pos = _INDENT.match(t, self.pos).end()
        tag = None
        if t.startswith("!", self.pos):
            m = _TAG.match(t, self.pos)
            if not m:
                self.fail("a malformed tag")
            tag = m.group()
            if not tag.startswith(("!!opencv-", "!opencv-")):
                self.fail(f"unsupported tag {tag} (only OpenCV's !!opencv-matrix and the like)")
            self.pos = _INDENT.match(t, m.end()).end()
        c = t[self.pos] if self.pos < len(t) else "\n"
        if c in "&*":
            self.fail("YAML anchors and aliases are not supported")
        if c in "|>":
            self.fail("YAML block scalars (| and >) are not supported")
        if c in "[{":
            node = self.flow(depth)
            self.line_end()
        elif c in "\n#":
            self.line_end()
            node = None
            ind = self.next_line()
            if ind is not None:
                if ind > indent:
                    p = self.pos + ind
                    if t.startswith("-", p) and (p + 1 == len(t) or t[p + 1] in " \t\n"):
                        node = self.block_seq(ind, depth)
                    else:
                        node = self.block_map(ind, depth)
            if node is None:
                node = _Scalar("", False, self.pos)
        elif c == '"':
            node = self.quoted(_DQ)
            self.line_end()
        elif c == "'":
            node = self.quoted(_SQ)
            self.line_end()
        else:
            p = self.pos
            m = _BLOCK_PLAIN.match(t, p)
            text = m.group()
            if ": " in text or text.endswith(":"):
                self.fail("an unquoted ':' inside a value (a mapping on one line is not supported)")
            self.pos = m.end()
            self.line_end()
            node = _Scalar(text, False, p)
        self.count()
        if tag is not None:
            if isinstance(node, _Scalar):
                self.fail(f"{tag} on a plain value")
            node.tag = tag
        return node

    # ----------------------------------------------------------------------------------- flow style
    def skip_flow_ws(self, json_style: bool | None = None):
        js = self.json if json_style is None else json_style
        self.pos = (_WS_JSON if js else _WS_YAML).match(self.text, self.pos).end()

    def flow(self, depth: int):
        """A `[...]` or `{...}` starting at self.pos (JSON or YAML flow style)."""
        self.check_depth(depth)
        t, start = self.text, self.pos
        if t[start] == "[":
            m = _FLAT.match(t, start)
            if m:  # the common case: a flat list of numbers, one linear C-level match
                self.pos = m.end()
                self.count()
                return _Seq(None, (start + 1, m.end() - 1), start)
            if _FLAT_TO_END.match(t, start):  # one more linear scan, instead of the slow path up to the end
                self.fail("a '[' that is never closed (numbers up to the end of the file)", start)
            self.pos += 1
            items = []
            while True:
                self.skip_flow_ws()
                if self.pos >= len(t):
                    self.fail("a '[' that is never closed", start)
                if t[self.pos] == "]":
                    if items:
                        self.fail("a ',' before ']'")
                    self.pos += 1
                    break
                self.path.append(f"[{len(items)}]")
                items.append(self.flow_value(depth + 1))
                self.path.pop()
                self.skip_flow_ws()
                if self.pos >= len(t):
                    self.fail("a '[' that is never closed", start)
                c = t[self.pos]
                self.pos += 1
                if c == "]":
                    break
                if c != ",":
                    self.fail(f"expected ',' or ']' in a list, got {c!r}", self.pos - 1)
                self.skip_flow_ws()
                if self.pos < len(t) and t[self.pos] == "]":
                    self.fail("a ',' before ']'")
            self.count()
            return _Seq(items, None, start)
        # a mapping
        self.pos += 1
        items: dict = {}
        while True:
            self.skip_flow_ws()
            if self.pos >= len(t):
                self.fail("a '{' that is never closed", start)
            if t[self.pos] == "}":
                if items:
                    self.fail("a ',' before '}'")
                self.pos += 1
                break
            p = self.pos
            m = _FLOW_KEY.match(t, p)
            if not m or (self.json and m.group(1) is None):
                self.fail("expected '\"key\": value'" if self.json else "expected 'key: value'", p)
            if m.group(1) is not None:
                key = self.decode_dq(m.group(1), p)
            elif m.group(2) is not None:
                key = m.group(2).replace("''", "'")
            else:
                key = m.group(3)
            self.count()
            if key in items:
                self.fail(f"duplicate key {_short(key)}", p)
            self.pos = m.end()
            self.path.append(key)
            items[key] = self.flow_value(depth + 1)
            self.path.pop()
            self.skip_flow_ws()
            if self.pos >= len(t):
                self.fail("a '{' that is never closed", start)
            c = t[self.pos]
            self.pos += 1
            if c == "}":
                break
            if c != ",":
                self.fail(f"expected ',' or '}}' in a mapping, got {c!r}", self.pos - 1)
            self.skip_flow_ws()
            if self.pos < len(t) and t[self.pos] == "}":
                self.fail("a ',' before '}'")
        self.count()
        return _Map(items, start)

    def flow_value(self, depth: int):
        self.check_depth(depth)
        self.skip_flow_ws()
        t = self.text
        if self.pos >= len(t):
            self.fail("the file ends inside a value")
        c = t[self.pos]
        if c in "[{":
            return self.flow(depth)
        self.count()
        if c == '"':
            return self.quoted(_DQ)
        if c in "&*":
            self.fail("YAML anchors and aliases are not supported")
        if c == "!":
            self.fail("tags inside [...] or {...} are not supported")
        if self.json:
            if c == "'":
                self.fail("JSON strings take double quotes")
            m = _JSON_PLAIN.match(t, self.pos)
            if not m:
                self.fail(f"not a JSON value: {t[self.pos]!r}")
            self.pos = m.end()
            return _Scalar(m.group(), False, m.start())
        if c == "'":
            return self.quoted(_SQ)
        m = _FLOW_PLAIN.match(t, self.pos)
        if not m:
            self.fail(f"expected a value, got {c!r}")
        self.pos = m.end()
        return _Scalar(m.group(), False, m.start())

    def quoted(self, pattern) -> _Scalar:
        p = self.pos
        m = pattern.match(self.text, p)
        if not m:
            self.fail("a quoted string that does not end on its line")
        self.pos = m.end()
        s = m.group()
        text = self.decode_dq(s[1:-1], p) if s[0] == '"' else s[1:-1].replace("''", "'")
        return _Scalar(text, True, p)

    def decode_dq(self, body: str, pos: int) -> str:
        if "\\" not in body:
            return body
        try:
            return json.loads(f'"{body}"')
        except ValueError:
            self.fail("a bad escape in a quoted string", pos)


# ---------------------------------------------------------------------------------------------- values
class _Reader:
    """Turns the parsed nodes (or plain Python objects) into a camera, naming the key in each error."""

    def __init__(self, where: str, text: str | None = None):
        self.where, self.text = where, text

    def fail(self, key: str, reason: str):
        raise InvalidInputError(f"{self.where}: {key}: {reason}")

    def number(self, v, key: str) -> float:
        if isinstance(v, _Scalar):
            s = v.text
            if v.quoted:
                self.fail(key, f"a string ({_short(s)}), not a number")
            if s in _BOOLEANS:
                self.fail(key, f"a boolean ({s}), not a number")
            if s in _NULLS:
                self.fail(key, "empty (null), expected a number")
            if _NONFINITE.match(s):
                self.fail(key, f"must be finite, got {s}")
            if len(s) > _MAX_NUMBER_CHARS:
                self.fail(key, f"a number of {len(s)} characters (at most {_MAX_NUMBER_CHARS})")
            if not _NUMBER.match(s):
                self.fail(key, f"not a number: {_short(s)}")
            x = float(s)
        elif isinstance(v, bool) or isinstance(v, np.bool_):
            self.fail(key, f"a boolean ({v}), not a number")
        elif isinstance(v, (int, np.integer)):
            if abs(int(v)) >= 2**1023:
                self.fail(key, f"an integer of {int(v).bit_length()} bits, out of range (must be finite)")
            x = float(v)
        elif isinstance(v, (float, np.floating)):
            x = float(v)
        elif isinstance(v, str):
            self.fail(key, f"a string ({_short(v)}), not a number")
        elif v is None:
            self.fail(key, "empty (null), expected a number")
        else:
            self.fail(key, f"a {_kind(v)}, expected a number")
        if not math.isfinite(x):
            self.fail(key, f"must be finite, got {x} (out of range)")
        return x

    def integer(self, v, key: str, lo: int, hi: int) -> int:
        x = self.number(v, key)
        if not x.is_integer():
            self.fail(key, f"must be a whole number, got {x!r}")
        if not lo <= x <= hi:
            self.fail(key, f"must be in {lo} ... {hi}, got {int(x)}")
        return int(x)

    def items(self, v, key: str) -> list:
        """The elements of a list node (at most _MAX_VALUES)."""
        if isinstance(v, _Seq):
            if v.span is not None:
                a, b = v.span
                body = self.text[a:b]
                n = 0 if not body.strip() else body.count(",") + 1
                if n > _MAX_VALUES:
                    self.fail(key, f"{n} values, far more than a camera has")
                if n == 0:
                    return []
                return [_Scalar(s.strip(), False, a) for s in body.split(",")]
            out = v.items
        elif isinstance(v, (list, tuple)):
            out = list(v)
        elif isinstance(v, np.ndarray):
            out = v.tolist() if v.ndim else [v.item()]
        else:
            self.fail(key, f"a {_kind(v)}, expected a list")
        if len(out) > _MAX_VALUES:
            self.fail(key, f"{len(out)} values, far more than a camera has")
        return out

    def matrix(self, v, key: str) -> list[list[float]]:
        """An opencv-matrix node, or nested lists (a flat list is one row): the rows of numbers."""
        if _is_map(v):
            return self.opencv_matrix(v, key)
        rows = self.items(v, key)
        if rows and all(_is_seq(r) for r in rows):
            out = [
                [self.number(x, f"{key}[{i}][{j}]") for j, x in enumerate(self.items(r, key))]
                for i, r in enumerate(rows)
            ]
            if len({len(r) for r in out}) > 1:
                self.fail(key, f"rows of different lengths ({', '.join(str(len(r)) for r in out)})")
            return out
        return [[self.number(x, f"{key}[{j}]") for j, x in enumerate(rows)]]

    def opencv_matrix(self, v, key: str) -> list[list[float]]:
        d = _map_items(v)
        tag = getattr(v, "tag", None)
        if tag is not None and tag not in _MATRIX_TAGS:
            self.fail(key, f"a {tag} node, expected an opencv-matrix")
        if "type_id" in d:
            tid = d["type_id"]
            tid = tid.text if isinstance(tid, _Scalar) else tid
            if tid != "opencv-matrix":
                self.fail(key, f"type_id {_short(str(tid))}, expected 'opencv-matrix'")
        extra = sorted(set(d) - {"type_id", "rows", "cols", "dt", "data"})
        if extra:
            self.fail(key, f"unexpected key {extra[0]!r} in an opencv-matrix (rows, cols, dt, data)")
        for need in ("rows", "cols", "data"):
            if need not in d:
                self.fail(key, f"an opencv-matrix needs rows, cols, dt and data; no {need}")
        r = self.integer(d["rows"], f"{key}.rows", 0, _MAX_VALUES)
        c = self.integer(d["cols"], f"{key}.cols", 0, _MAX_VALUES)
        dt = "d"
        if "dt" in d:
            dtv = d["dt"]
            dt = dtv.text if isinstance(dtv, _Scalar) else dtv
            if not isinstance(dt, str) or not re.fullmatch(r"[ucwsihfd]", dt):
                if isinstance(dt, str) and re.fullmatch(r"[1-9][ucwsihfd]", dt):
                    self.fail(f"{key}.dt", f"{dt!r}: a {dt[0]}-channel matrix, expected one channel")
                self.fail(f"{key}.dt", f"unknown element type {_short(str(dt))} (one of u c w s i h f d)")
        vals = [self.number(x, f"{key}.data[{i}]") for i, x in enumerate(self.items(d["data"], f"{key}.data"))]
        if len(vals) != r * c:
            self.fail(f"{key}.data", f"{len(vals)} values for a {r}x{c} matrix")
        if dt in "ucwsi" and not all(x.is_integer() for x in vals):
            self.fail(f"{key}.data", f"non-integer values in a matrix of integer type {dt!r}")
        return [vals[i * c : (i + 1) * c] for i in range(r)]

    def camera(self, d) -> Camera:
        if not _is_map(d):
            raise InvalidInputError(f"{self.where}: expected a mapping with camera_matrix (or K) and the image size")
        d = _map_items(d)
        kk = self.one_of(d, ("camera_matrix", "K"))
        if kk is None:
            raise InvalidInputError(
                f"{self.where}: no camera_matrix (or K): expected OpenCV FileStorage YAML/JSON or hullnav's JSON"
            )
        K = self.matrix(d[kk], kk)
        if len(K) != 3 or any(len(r) != 3 for r in K):
            self.fail(kk, f"expected a 3x3 matrix, got {_shape(K)}")
        for i in range(3):
            for j in range(3):
                if abs(K[i][j]) > MAX_PIXEL_VALUE:
                    self.fail(f"{kk}[{i}][{j}]", f"{K[i][j]!r} is out of range (|value| <= {MAX_PIXEL_VALUE:g} px)")
        dk = self.one_of(d, ("distortion_coefficients", "dist"))
        dist = None
        dv = d[dk] if dk is not None else None
        if dv is not None and not (isinstance(dv, _Scalar) and not dv.quoted and dv.text in _NULLS):
            m = self.matrix(dv, dk)
            if len(m) == 1:
                dist = m[0]
            elif all(len(r) == 1 for r in m):
                dist = [r[0] for r in m]
            else:
                self.fail(dk, f"expected (n,), (1, n) or (n, 1) coefficients, got {_shape(m)}")
            if len(dist) not in (0, 4, 5, 8):
                self.fail(
                    dk,
                    f"{len(dist)} coefficients; hullnav models 4, 5 or 8 (k1, k2, p1, p2[, k3[, k4, k5, k6]]), "
                    "thin-prism and tilt terms are not modelled",
                )
            for i, x in enumerate(dist):
                if abs(x) > MAX_DISTORTION_COEFFICIENT:
                    self.fail(
                        f"{dk}[{i}]",
                        f"{x!r} is out of range for the distortion model (|k| <= {MAX_DISTORTION_COEFFICIENT:g})",
                    )
        size = None
        if "image_size" in d:
            s = self.items(d["image_size"], "image_size")
            if len(s) != 2:
                self.fail("image_size", f"expected [width, height], got {len(s)} values")
            size = (
                self.integer(s[0], "image_size[0]", 1, _MAX_SIZE),
                self.integer(s[1], "image_size[1]", 1, _MAX_SIZE),
            )
        if "image_width" in d or "image_height" in d:
            for k in ("image_width", "image_height"):
                if k not in d:
                    self.fail(k, "missing (image_width and image_height come together)")
            wh = (
                self.integer(d["image_width"], "image_width", 1, _MAX_SIZE),
                self.integer(d["image_height"], "image_height", 1, _MAX_SIZE),
            )
            if size is not None and size != wh:
                self.fail("image_size", f"{list(size)} disagrees with image_width/image_height {list(wh)}")
            size = wh
        if size is None:
            raise InvalidInputError(f"{self.where}: no image size (image_size, or image_width and image_height)")
        try:
            return Camera.from_opencv(K, dist, size)
        except HullnavError as exc:
            msg = str(exc)
            key = dk if "distortion" in msg or "dist " in msg else "image size" if "image_size" in msg else kk
            raise InvalidInputError(f"{self.where}: {key}: {msg}") from None
        except (TypeError, ValueError) as exc:  # pragma: no cover - the values are plain floats
            raise InvalidInputError(f"{self.where}: {kk}: {exc}") from None

    def one_of(self, d: dict, names: tuple[str, str]):
        present = [n for n in names if n in d]
        if len(present) > 1:
            self.fail(present[1], f"given together with {present[0]}: give one")
        return present[0] if present else None


def _path_text(path: list[str]) -> str:
    parts = [
        p if len(p) <= 40 else p[:37] + "..." for p in (path if len(path) <= 8 else [*path[:3], "...", *path[-3:]])
    ]
    return "".join(p if p.startswith("[") else "." + p for p in parts).lstrip(".")


def _is_map(v) -> bool:
    return isinstance(v, (_Map, dict))


def _is_seq(v) -> bool:
    return isinstance(v, (_Seq, list, tuple, np.ndarray))


def _map_items(v) -> dict:
    return v.items if isinstance(v, _Map) else v


def _kind(v) -> str:
    if isinstance(v, _Scalar):
        return f"single value ({_short(v.text)})"
    if _is_map(v):
        return "mapping"
    if _is_seq(v):
        return "list"
    return type(v).__name__


def _shape(rows: list[list[float]]) -> str:
    return f"{len(rows)}x{len(rows[0]) if rows else 0}"


def _short(s: str) -> str:
    return repr(s if len(s) <= 40 else s[:37] + "...")


# ---------------------------------------------------------------------------------------------- files
def _path_name(path, who: str) -> str:
    if isinstance(path, bool) or not isinstance(path, (str, bytes, os.PathLike)):
        raise InvalidInputError(f"{who}: path must be a str or os.PathLike, got {type(path).__name__}")
    try:
        name = os.fspath(path)
    except TypeError as exc:
        raise InvalidInputError(f"{who}: path must be a str or os.PathLike ({exc})") from None
    name = os.fsdecode(name) if isinstance(name, bytes) else name
    if "\x00" in name:
        raise InvalidInputError(f"{who}: the path contains a NUL character")
    if not name:
        raise InvalidInputError(f"{who}: the path is empty")
    return name


def _read_text(name: str) -> str:
    """The file's text: a regular file of at most MAX_CAMERA_FILE_BYTES, checked before it is read."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InvalidInputError(f"{name}: no such file") from None
    except PermissionError:
        raise InvalidInputError(f"{name}: permission denied") from None
    except OSError as exc:
        raise InvalidInputError(f"{name}: cannot open ({exc.strerror or exc})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            what = (
                "a directory"
                if stat.S_ISDIR(st.st_mode)
                else "a pipe (FIFO)"
                if stat.S_ISFIFO(st.st_mode)
                else "a device"
                if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                else "a socket or other special file"
            )
            raise InvalidInputError(f"{name}: {what}, not a regular camera file")
        if st.st_size > MAX_CAMERA_FILE_BYTES:
            raise InvalidInputError(
                f"{name}: {st.st_size} bytes, larger than the {MAX_CAMERA_FILE_BYTES >> 20} MiB limit for camera files"
            )
        chunks, total = [], 0
        while total <= MAX_CAMERA_FILE_BYTES:  # bounded even if the file grows after the check
            b = os.read(fd, MAX_CAMERA_FILE_BYTES + 1 - total)
            if not b:
                break
            chunks.append(b)
            total += len(b)
    except OSError as exc:
        raise InvalidInputError(f"{name}: cannot read ({exc.strerror or exc})") from None
    finally:
        os.close(fd)
    if total > MAX_CAMERA_FILE_BYTES:
        raise InvalidInputError(f"{name}: larger than the {MAX_CAMERA_FILE_BYTES >> 20} MiB limit for camera files")
    raw = b"".join(chunks)
    del chunks
    if b"\x00" in raw:
        raise InvalidInputError(f"{name}: not a text file (contains NUL bytes)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidInputError(f"{name}: not UTF-8 text (byte {exc.start})") from None
    if text.startswith("\ufeff"):
        text = text[1:]
    if "\r" in text:
        text = text.replace("\r\n", "\n")
        if "\r" in text:
            raise InvalidInputError(f"{name}: a carriage return outside a line end")
    return text


def read_camera(path) -> Camera:
    """Read a camera from an OpenCV FileStorage YAML or JSON file, or hullnav's JSON form.

    The reader is strict and bounded: the formats, keys and limits are in the module documentation
    and docs/hostile.md ("Camera files").

    Parameters
    ----------
    path : str or os.PathLike
        The file; YAML or JSON is told by its content (JSON starts with ``{``), not its name.

    Returns
    -------
    Camera
        The camera the file describes.

    Raises
    ------
    InvalidInputError
        A path that is not a str or path, a missing, unreadable, special or too large file, OpenCV XML,
        a syntax error, a duplicate key, an anchor or alias, nesting too deep, no camera matrix or image
        size, a value that is not a finite number, a wrong shape, an out-of-range value, or values that
        do not make a camera. The message names the file, the key (or line) and the reason.
    """
    name = _path_name(path, "read_camera")
    text = _read_text(name)
    root = _Parser(text, name).document()
    return _Reader(name, text).camera(root)


def camera_from_dict(d: dict, where: str = "camera") -> Camera:
    """A camera from a mapping of plain Python values (as ``json.load`` returns), with the file's checks.

    Parameters
    ----------
    d : dict
        ``K`` or ``camera_matrix``, ``dist`` or ``distortion_coefficients`` (optional), ``image_size``
        or ``image_width`` and ``image_height``; matrices as nested lists or opencv-matrix mappings.
    where : str
        The name used in error messages.

    Returns
    -------
    Camera
        The camera.

    Raises
    ------
    InvalidInputError
        As :func:`read_camera` for the values.
    """
    return _Reader(where).camera(d)


def camera_to_dict(camera: Camera) -> dict:
    """The camera as hullnav's simple JSON mapping (``K``, ``dist``, ``image_size``).

    Parameters
    ----------
    camera : Camera
        The camera.

    Returns
    -------
    dict
        ``{"K": 3x3 list, "dist": list, "image_size": [w, h]}``.
    """
    K, dist, (w, h) = camera.to_opencv()
    return {"K": np.asarray(K).tolist(), "dist": np.asarray(dist).tolist(), "image_size": [_size(w), _size(h)]}


def _size(v: float):
    v = float(v)
    return int(v) if v.is_integer() else v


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
        The file (overwritten); its folder must exist.
    format : {"yaml", "json"}, optional
        Default: "json" for a name ending in .json, else "yaml".

    Returns
    -------
    None
        The file is written; :func:`read_camera` and ``cv2.FileStorage`` read it back.

    Raises
    ------
    InvalidInputError
        `camera` not a :class:`Camera`, a path that is not a str or path, an unknown `format`, a camera
        whose image size is not whole pixels, or a file that cannot be written (a missing folder, a
        directory, no permission), named in the message.
    """
    if not isinstance(camera, Camera):
        raise InvalidInputError(f"camera must be a hullnav.Camera, got {type(camera).__name__}")
    where = _path_name(path, "write_camera")
    if format is not None and not isinstance(format, str):
        raise InvalidInputError(f"format must be 'yaml' or 'json', got {format!r}")
    fmt = format or ("json" if where.lower().endswith(".json") else "yaml")
    if fmt not in ("yaml", "json"):
        raise InvalidInputError(f"format must be 'yaml' or 'json', got {format!r}")
    K, dist, (w, h) = camera.to_opencv()
    if not (float(w).is_integer() and float(h).is_integer()):
        raise InvalidInputError(
            f"{where}: the camera's image size {w} x {h} is not whole pixels; a camera file needs it"
        )
    if fmt == "json":
        text = json.dumps(camera_to_dict(camera), indent=2) + "\n"
    else:
        text = (
            "%YAML:1.0\n---\n"
            f"image_width: {int(w)}\n"
            f"image_height: {int(h)}\n"
            + _yaml_matrix("camera_matrix", np.asarray(K))
            + _yaml_matrix("distortion_coefficients", np.asarray(dist).reshape(1, -1))
        )
    folder = os.path.dirname(os.path.abspath(where))
    try:
        with open(where, "w", encoding="utf-8") as fh:
            fh.write(text)
    except FileNotFoundError:
        raise InvalidInputError(f"{where}: cannot write: no such folder {folder}") from None
    except IsADirectoryError:
        raise InvalidInputError(f"{where}: cannot write: it is a directory") from None
    except PermissionError:
        raise InvalidInputError(f"{where}: cannot write: permission denied") from None
    except OSError as exc:
        raise InvalidInputError(f"{where}: cannot write ({exc.strerror or exc})") from None
