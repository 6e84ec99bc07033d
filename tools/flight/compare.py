"""Compare the flight frame program's outputs with the host build and with Python; print the budgets.

    python3 tools/flight/compare.py OUT_DIR        (what tools/flight/check.sh runs after building)

OUT_DIR holds host/, aarch64/ and m7/, each with frame.out (the program's output) and rc (its exit
status), plus the build products (frame.o, the linked image, frame.map, *.su). For every frame and
target: the selected indices must equal Python's (``hullnav.select`` on the target's own inputs,
which are bit-identical on every target) and the host build's; PDOP/ADOP/GDOP, the optimal bound
and the pose estimate (R, t, RMS, PDOP/ADOP of its covariance; ``hullnav.estimate_pose`` on the
target's own measurements) must agree to REL relative (arrays: in the max norm of the array).
Prints one table and exits 0 only when everything matches. tests/test_flight.py imports this module.
"""

from __future__ import annotations

import math
import re
import struct
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

REL = 1e-12  # selections: PDOP / ADOP / GDOP and a completed search's bound
BOUND_LIMITED_REL = 1e-2  # the bound of a search stopped by its node budget (see docs/flight.md)
EST_REL = 1e-6  # pose estimates: an iteration stopped at its tolerance (see docs/flight.md)
TARGETS = ("host", "aarch64", "m7")
METHODS = ("hull", "exchange", "optimal")
CRITERIA = ("pdop", "adop", "gdop", "logdet")
STACK_LIMIT = 16 * 1024  # issue #16: stack <= 16 KiB for every method
STATIC_LIMIT_64 = 256 * 1024  # issue #16: static memory for n = 64 <= 256 KiB
# Symbols that must not be in the bare-metal image: heap (newlib's allocator), C++ allocation,
# exceptions, unwinding and RTTI. (malloc/free are the startup's traps, checked separately.)
FORBIDDEN = re.compile(
    r"^(_malloc_r|_free_r|_sbrk|_sbrk_r|_Znw|_Zna|_Zdl|_Zda|__cxa_|__gxx_personality|_Unwind_|"
    r"__aeabi_unwind_cpp_pr|__gnu_unwind|_ZTI|_ZTS|_ZTV10__cxxabiv)"
)
# Exception tables proper. (.ARM.exidx unwind-index entries are allowed without a personality
# routine or unwinder in the image: libgcc's 64-bit division helper carries one, 8 bytes.)
FORBIDDEN_SECTIONS = (".ARM.extab", ".gcc_except_table", ".eh_frame")

HEX_KEYS = {"pdop", "adop", "gdop", "phi", "lower_bound", "rms", "time_limit", "xy", "R", "t", "tick_hz"}


def h2d(s: str) -> float:
    return struct.unpack(">d", bytes.fromhex(s))[0]


def _fields(tokens: list[str], keys: set[str]) -> dict:
    """key value... pairs; a key's values run to the next key (values are ints or 16-digit hex)."""
    out: dict = {}
    key = None
    for tok in tokens:
        if tok in keys:
            key = tok
            out[key] = []
        elif key is not None:
            out[key].append(h2d(tok) if key in HEX_KEYS else int(tok))
    return {k: (v[0] if len(v) == 1 and k not in ("idx", "xy", "R", "t", "mask") else v) for k, v in out.items()}


SELECT_KEYS = {
    "status",
    "reason",
    "k",
    "n_candidates",
    "hull_size",
    "nodes",
    "ticks",
    "stack",
    "pdop",
    "adop",
    "gdop",
    "phi",
    "has_bound",
    "lower_bound",
    "idx",
}
ESTIMATE_KEYS = {"status", "iterations", "ticks", "stack", "xy", "R", "t", "rms", "pdop", "adop"}
ROBUST_KEYS = {
    "status",
    "stage",
    "n_inliers",
    "iterations",
    "lo_runs",
    "ticks",
    "stack",
    "mask",
    "idx",
    "xy",
    "R",
    "t",
    "rms",
    "pdop",
    "adop",
}


@dataclass
class Frame:
    spec: dict
    t: list = field(default_factory=list)
    angles: list = field(default_factory=list)
    points: list = field(default_factory=list)
    sigma: list = field(default_factory=list)
    visible: dict = field(default_factory=dict)
    select: dict = field(default_factory=dict)
    estimate: dict = field(default_factory=dict)
    robust: dict = field(default_factory=dict)  # the robust frame (frame.hpp)
    ticks: int = 0


@dataclass
class Run:
    target: str = ""
    tick_hz: float = 0.0
    workspace: list = field(default_factory=list)
    frames: list = field(default_factory=list)
    stack_total: dict = field(default_factory=dict)
    heap_calls: int | None = None
    end: str = ""


def parse(text: str) -> Run:
    run = Run()
    fr: Frame | None = None
    for line in text.splitlines():
        tok = line.split()
        if not tok:
            continue
        kind, rest = tok[0], tok[1:]
        if kind == "target":
            run.target = rest[0]
            run.tick_hz = h2d(rest[4])
        elif kind == "workspace":
            run.workspace.append(_fields(rest, {"n", *METHODS}))
        elif kind == "frame":
            fr = Frame(
                spec=_fields(rest[1:], {"m", "crit", "planar", "per_point_sigma", "max_nodes", "time_limit", "seed"})
            )
            fr.spec["index"] = int(rest[0])
            run.frames.append(fr)
        elif kind == "pose":
            vals = [h2d(x) for x in rest]
            fr.t, fr.angles = vals[:3], vals[3:]
        elif kind == "points":
            fr.points = [h2d(x) for x in rest]
        elif kind == "sigma":
            fr.sigma = [h2d(x) for x in rest]
        elif kind == "visible":
            fr.visible = _fields(rest, {"status", "ticks", "idx"})
        elif kind == "select":
            fr.select[rest[0]] = _fields(rest[1:], SELECT_KEYS)
        elif kind == "estimate":
            fr.estimate[rest[0]] = _fields(rest[1:], ESTIMATE_KEYS)
        elif kind == "robust":
            fr.robust = _fields(rest, ROBUST_KEYS)
        elif kind == "frame_end":
            fr.ticks = int(rest[1])
        elif kind == "stack_total":
            run.stack_total = _fields(rest, {"max_call_depth", "high_water_since_last_paint", "reserved"})
        elif kind == "heap":
            run.heap_calls = int(rest[1])
        elif kind == "end":
            run.end = rest[0]
    return run


# ---------------------------------------------------------------------------------------------
# Comparison.

# Largest relative deviation seen per (target, quantity), for the report.
DEVIATION: dict[tuple[str, str], float] = {}


def _note(cat, dev: float) -> None:
    if cat is not None:
        DEVIATION[cat] = max(DEVIATION.get(cat, 0.0), dev)


def _close(a: float, b: float, rel: float = REL, cat=None) -> bool:
    if math.isinf(a) or math.isinf(b) or math.isnan(a) or math.isnan(b):
        return a == b or (math.isnan(a) and math.isnan(b))
    scale = max(abs(a), abs(b))
    dev = abs(a - b) / scale if scale > 0 else 0.0
    _note(cat, dev)
    return dev <= rel


def _close_arr(a, b, rel: float = REL, cat=None) -> bool:
    if len(a) != len(b):
        return False
    scale = max([abs(x) for x in a] + [abs(x) for x in b] + [0.0])
    dev = max((abs(x - y) for x, y in zip(a, b)), default=0.0) / scale if scale > 0 else 0.0
    _note(cat, dev)
    return dev <= rel


def _value_from_phi(crit: str, phi: float) -> float:
    if crit == "logdet" or not math.isfinite(phi):
        return phi
    return math.sqrt(max(phi, 0.0))


def python_reference(fr: Frame) -> dict:
    """hullnav.select / dop / estimate_pose on the frame's inputs (as the target printed them)."""
    import numpy as np

    import hullnav

    cam = hullnav.Camera.paper()
    pose = hullnav.Pose.from_euler(fr.t, fr.angles, degrees=False)
    pts = np.array(fr.points).reshape(-1, 3)
    per_point = bool(fr.spec["per_point_sigma"])
    sig = np.array(fr.sigma) if per_point else 1.0
    crit = CRITERIA[fr.spec["crit"]]
    ref = {}
    for method in METHODS:
        kw = {}
        if method == "optimal":
            kw["gap_tol"] = 0.0  # as frame.cpp: a completed search is proven exact
            kw["time_limit"] = fr.spec["time_limit"]
            if fr.spec["max_nodes"] > 0:
                kw["max_nodes"] = fr.spec["max_nodes"]
        s = hullnav.select(cam, pose, pts, method=method, criterion=crit, sigma_px=sig, **kw)
        d = hullnav.dop(cam, pose, pts, subset=s.indices, sigma_px=sig)
        r = {
            "idx": [int(i) for i in s.indices],
            "status": s.status,
            "pdop": s.pdop,
            "adop": s.adop,
            "gdop": s.gdop,
            "lower_bound": s.lower_bound,
            "dop": (d.pdop, d.adop, d.gdop),
        }
        est = fr.estimate.get(method)
        if est is not None:
            idx = np.array(r["idx"])
            xy = np.array(est["xy"]).reshape(-1, 2)
            e = hullnav.estimate_pose(cam, pts[idx], xy, sigma_px=(sig[idx] if per_point else 1.0))
            G = np.asarray(e.covariance)
            r["estimate"] = {
                "R": np.asarray(e.pose.rotation).ravel().tolist(),
                "t": list(map(float, e.pose.position)),
                "rms": float(e.reprojection_rms),
                "pdop": math.sqrt(G[0, 0] + G[1, 1] + G[2, 2]),
                "adop": math.sqrt(G[3, 3] + G[4, 4] + G[5, 5]),
                "iterations": int(e.iterations),
            }
        ref[method] = r
    if fr.robust:  # the robust frame: hullnav.pose_from_image on the target's own measurements
        xy = np.array(fr.robust["xy"]).reshape(-1, 2)
        res = hullnav.pose_from_image(cam, pts, xy, "exchange", criterion=crit, seed=fr.spec["seed"])
        G = np.asarray(res.estimate.covariance)
        ref["robust"] = {
            "mask": [int(b) for b in res.consensus.mask],
            "idx": [int(i) for i in res.selection.indices],
            "R": np.asarray(res.pose.rotation).ravel().tolist(),
            "t": list(map(float, res.pose.position)),
            "rms": float(res.estimate.reprojection_rms),
            "pdop": math.sqrt(G[0, 0] + G[1, 1] + G[2, 2]),
            "adop": math.sqrt(G[3, 3] + G[4, 4] + G[5, 5]),
        }
    return ref


STATUS = {0: "ok", 8: "time_limit"}


def compare_with_python(fr: Frame, ref: dict, target: str = "") -> list[str]:
    """Mismatches between one target's frame and Python's (empty: the frame matches)."""
    bad = []
    for method in METHODS:
        c, r = fr.select.get(method), ref[method]
        where = f"frame {fr.spec['index']} {method}"
        if c is None:
            bad.append(f"{where}: missing")
            continue
        if c["idx"] != r["idx"]:
            bad.append(f"{where}: indices {c['idx']} != Python {r['idx']}")
        if STATUS.get(c["status"], str(c["status"])) != r["status"]:
            bad.append(f"{where}: status {c['status']} != Python {r['status']}")
        for q, pyv in zip(("pdop", "adop", "gdop"), r["dop"]):
            if not _close(c[q], r[q], cat=(target, "dop")):
                bad.append(f"{where}: {q} {c[q]!r} != Python select {r[q]!r}")
            if not _close(c[q], pyv, cat=(target, "dop")):
                bad.append(f"{where}: {q} {c[q]!r} != Python dop {pyv!r}")
        if bool(c["has_bound"]) != (r["lower_bound"] is not None):
            bad.append(f"{where}: bound given {bool(c['has_bound'])}, Python {r['lower_bound'] is not None}")
        elif c["has_bound"]:
            limited = c["status"] != 0
            rel = BOUND_LIMITED_REL if limited else REL
            if not _close(
                c["lower_bound"], r["lower_bound"], rel, cat=(target, "bound, limited" if limited else "bound")
            ):
                bad.append(f"{where}: lower bound {c['lower_bound']!r} != Python {r['lower_bound']!r}")
        e, re_ = fr.estimate.get(method), r.get("estimate")
        if e is None or re_ is None:
            bad.append(f"{where}: pose estimate missing")
            continue
        if e["status"] != 0:
            bad.append(f"{where}: pose estimate status {e['status']}")
        for q in ("R", "t"):
            if not _close_arr(e[q], re_[q], EST_REL, cat=(target, "estimate")):
                bad.append(f"{where}: estimate {q} {e[q]} != Python {re_[q]}")
        for q in ("rms", "pdop", "adop"):
            if not _close(e[q], re_[q], EST_REL, cat=(target, "estimate")):
                bad.append(f"{where}: estimate {q} {e[q]!r} != Python {re_[q]!r}")
    where = f"frame {fr.spec['index']} robust"
    c, r = fr.robust, ref.get("robust")
    if not c or r is None:
        bad.append(f"{where}: missing")
        return bad
    if c["status"] != 0:
        bad.append(f"{where}: status {c['status']} at stage {c['stage']}")
    if c["mask"] != r["mask"]:
        bad.append(f"{where}: inliers {c['mask']} != Python {r['mask']}")
    if c["idx"] != r["idx"]:
        bad.append(f"{where}: indices {c['idx']} != Python {r['idx']}")
    for q in ("R", "t"):
        if not _close_arr(c[q], r[q], EST_REL, cat=(target, "robust")):
            bad.append(f"{where}: {q} {c[q]} != Python {r[q]}")
    for q in ("rms", "pdop", "adop"):
        if not _close(c[q], r[q], EST_REL, cat=(target, "robust")):
            bad.append(f"{where}: {q} {c[q]!r} != Python {r[q]!r}")
    return bad


def compare_runs(a: Run, b: Run, target: str = "") -> list[str]:
    """Mismatches of run a against run b (the host build): inputs bit-identical, indices identical,
    values to the same tolerances as against Python."""
    bad = []
    if len(a.frames) != len(b.frames):
        return [f"{len(a.frames)} frames, host {len(b.frames)}"]
    for fa, fb in zip(a.frames, b.frames):
        where = f"frame {fa.spec['index']}"
        if fa.points != fb.points or fa.sigma != fb.sigma or fa.t != fb.t or fa.angles != fb.angles:
            bad.append(f"{where}: inputs differ from the host's")
        if fa.visible.get("idx") != fb.visible.get("idx"):
            bad.append(f"{where}: visible set differs from the host's")
        for m in METHODS:
            sa, sb = fa.select.get(m, {}), fb.select.get(m, {})
            if sa.get("idx") != sb.get("idx") or sa.get("status") != sb.get("status"):
                bad.append(f"{where} {m}: indices/status differ from the host's")
            for q in ("pdop", "adop", "gdop"):
                if q in sa and q in sb and not _close(sa[q], sb[q], cat=(target, "dop vs host")):
                    bad.append(f"{where} {m}: {q} {sa[q]!r} != host {sb[q]!r}")
            if sa.get("has_bound") and sb.get("has_bound"):
                limited = sa["status"] != 0
                if not _close(
                    sa["lower_bound"],
                    sb["lower_bound"],
                    BOUND_LIMITED_REL if limited else REL,
                    cat=(target, "bound vs host, limited" if limited else "bound vs host"),
                ):
                    bad.append(f"{where} {m}: lower bound {sa['lower_bound']!r} != host {sb['lower_bound']!r}")
            ea, eb = fa.estimate.get(m, {}), fb.estimate.get(m, {})
            for q in ("R", "t"):
                if q in ea and q in eb and not _close_arr(ea[q], eb[q], EST_REL, cat=(target, "estimate vs host")):
                    bad.append(f"{where} {m}: estimate {q} differs from the host's")
            for q in ("rms", "pdop", "adop"):
                if q in ea and q in eb and not _close(ea[q], eb[q], EST_REL, cat=(target, "estimate vs host")):
                    bad.append(f"{where} {m}: estimate {q} {ea[q]!r} != host {eb[q]!r}")
        ra, rb = fa.robust, fb.robust
        # the measurements are simulated from each target's own projections (equal to ~1e-15, FMA)
        if "xy" in ra and "xy" in rb and not _close_arr(ra["xy"], rb["xy"], REL, cat=(target, "robust xy vs host")):
            bad.append(f"{where} robust: measurements differ from the host's")
        if ra.get("mask") != rb.get("mask") or ra.get("idx") != rb.get("idx"):
            bad.append(f"{where} robust: inliers or indices differ from the host's")
        if ra.get("iterations") != rb.get("iterations"):
            bad.append(f"{where} robust: {ra.get('iterations')} hypotheses, host {rb.get('iterations')}")
        for q in ("R", "t"):
            if q in ra and q in rb and not _close_arr(ra[q], rb[q], EST_REL, cat=(target, "robust vs host")):
                bad.append(f"{where} robust: {q} differs from the host's")
    return bad


# ---------------------------------------------------------------------------------------------
# Budgets from the build products.


def _tool(target: str, name: str) -> str:
    return {"host": "", "aarch64": "aarch64-linux-gnu-", "m7": "arm-none-eabi-"}[target] + name


def section_sizes(target: str, path: Path) -> dict:
    """Section name -> size (bytes), from `size -A`."""
    out = subprocess.run([_tool(target, "size"), "-A", str(path)], capture_output=True, text=True, check=True).stdout
    sizes = {}
    for line in out.splitlines()[2:]:
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def object_budget(target: str, obj: Path) -> dict:
    """text / data / bss of the frame program's own object file (the core as compiled in)."""
    s = section_sizes(target, obj)
    text = sum(v for k, v in s.items() if k.startswith(".text") or k.startswith(".rodata"))
    data = sum(v for k, v in s.items() if k.startswith(".data"))
    bss = sum(v for k, v in s.items() if k.startswith(".bss"))
    return {"text": text, "data": data, "bss": bss}


def image_budget(target: str, image: Path) -> dict:
    s = section_sizes(target, image)
    text = sum(v for k, v in s.items() if k in (".text", ".isr_vector", ".rodata") or k.startswith(".text"))
    return {
        "text": text,
        "data": s.get(".data", 0),
        "bss": s.get(".bss", 0),
        "stack": s.get(".stack", 0),
        "sections": s,
    }


def symbols(target: str, image: Path) -> list[str]:
    out = subprocess.run([_tool(target, "nm"), str(image)], capture_output=True, text=True, check=True).stdout
    return [line.split()[-1] for line in out.splitlines() if line.split()]


def image_hygiene(target: str, out_dir: Path) -> list[str]:
    """Problems with the bare-metal image: forbidden symbols or sections; malloc/free not the traps."""
    if target != "m7":
        return []
    image = out_dir / "m7" / "frame.elf"
    bad = [f"m7 image: symbol {s}" for s in symbols(target, image) if FORBIDDEN.match(s)]
    secs = section_sizes(target, image)
    bad += [f"m7 image: section {s} ({secs[s]} bytes)" for s in FORBIDDEN_SECTIONS if secs.get(s, 0) > 0]
    mp = (out_dir / "m7" / "frame.map").read_text()
    if re.search(r"lib_a-(malloc|mallocr|freer|sbrkr)\.o", mp):
        bad.append("m7 image: newlib's allocator is linked in")
    return bad


def stack_usage_max(out_dir: Path, target: str) -> tuple[int, str]:
    """Largest single-function frame from -fstack-usage (the .su of frame.o)."""
    best, name = 0, ""
    for su in (out_dir / target).glob("*.su"):
        for line in su.read_text().splitlines():
            parts = line.rsplit("\t", 2)
            if len(parts) == 3 and parts[1].isdigit() and int(parts[1]) > best:
                best, name = int(parts[1]), parts[0]
    return best, name


# ---------------------------------------------------------------------------------------------


def main(argv: list[str]) -> int:
    out_dir = Path(argv[1]) if len(argv) > 1 else Path("build/flight")
    runs: dict[str, Run] = {}
    problems: list[str] = []
    for t in TARGETS:
        f = out_dir / t / "frame.out"
        rc = (out_dir / t / "rc").read_text().strip() if (out_dir / t / "rc").exists() else "?"
        if not f.exists():
            problems.append(f"{t}: no output")
            continue
        runs[t] = parse(f.read_text())
        if rc != "0" or runs[t].end != "ok":
            problems.append(f"{t}: run exited {rc}, end {runs[t].end or 'missing'}")
    if "host" not in runs:
        print("\n".join(problems))
        return 1

    matched: dict[str, int] = {}
    for t, run in runs.items():
        bad_frames = set()
        for fr in run.frames:
            bad = compare_with_python(fr, python_reference(fr), t)
            problems += [f"{t} {x}" for x in bad]
            if bad:
                bad_frames.add(fr.spec["index"])
        if t != "host":
            host_bad = compare_runs(run, runs["host"], t)
            problems += [f"{t} (vs host) {x}" for x in host_bad]
            bad_frames |= {int(x.split()[1].rstrip(":")) for x in host_bad if x.startswith("frame ")}
        matched[t] = len(run.frames) - len(bad_frames)
        if run.heap_calls:
            problems.append(f"{t}: {run.heap_calls} heap calls during the frames")
        problems += image_hygiene(t, out_dir)

    # Budget table.
    rows = []
    for t, run in runs.items():
        if t == "m7":
            b = image_budget(t, out_dir / "m7" / "frame.elf")
            text, static = b["text"], b["data"] + b["bss"]
            text_note = "image"
        else:
            b = object_budget(t, out_dir / t / "frame.o")
            text, static = b["text"], b["data"] + b["bss"]
            text_note = "frame.o"
        calls = (
            [s["stack"] for fr in run.frames for s in fr.select.values()]
            + [e["stack"] for fr in run.frames for e in fr.estimate.values()]
            + [fr.robust["stack"] for fr in run.frames if fr.robust]
        )
        max_stack = max(calls, default=-256) + 256  # + the unpainted gap below the caller's frame
        if max_stack > STACK_LIMIT:
            problems.append(f"{t}: a call used {max_stack} bytes of stack (> {STACK_LIMIT})")
        ticks = [fr.ticks for fr in run.frames]
        per_frame_us = 1e6 * sum(ticks) / len(ticks) / run.tick_hz
        rows.append(
            (
                t,
                text_note,
                text,
                static,
                max_stack,
                f"{matched[t]}/{len(run.frames)}",
                per_frame_us,
                run.stack_total.get("max_call_depth", -1),
            )
        )
    ws64 = next((max(w[m] for m in METHODS) for w in runs["host"].workspace if w["n"] == 64), None)
    if ws64 is not None and ws64 > STATIC_LIMIT_64:
        problems.append(f"workspace for n = 64: {ws64} bytes (> {STATIC_LIMIT_64})")

    print(f"{'target':<10} {'text (what)':>18} {'static B':>9} {'max stack B':>11} {'frames':>7} {'us/frame*':>10}")
    for t, note, text, static, st, fm, us, _ in rows:
        print(f"{t:<10} {text:>9} ({note:>7}) {static:>9} {st:>11} {fm:>7} {us:>10.0f}")
    print(
        "* host: native time on this machine; aarch64: qemu-user wall time; m7: qemu -icount instructions/1000"
        " (25 MHz ticks x 40) -- emulated, not real-time figures"
    )
    print("static B: .data + .bss (m7: the whole image, stack excluded; others: the frame program's object)")
    print(
        "engine workspace, select_workspace_size (bytes, worst case k = n): "
        + "; ".join(f"n = {w['n']}: " + ", ".join(f"{m} {w[m]}" for m in METHODS) for w in runs["host"].workspace)
    )
    for t, run in runs.items():  # per call, mean over the frames
        unit, f = ("k instr", 40 / 1000) if t == "m7" else ("us", 1e6 / run.tick_hz)
        parts = []
        for m in METHODS:
            sel = [fr.select[m]["ticks"] for fr in run.frames if m in fr.select]
            est = [fr.estimate[m]["ticks"] for fr in run.frames if m in fr.estimate]
            if sel:
                parts.append(f"select {m} {f * sum(sel) / len(sel):.0f}")
            if est:
                parts.append(f"estimate after {m} {f * sum(est) / len(est):.0f}")
        rob = [fr.robust["ticks"] for fr in run.frames if fr.robust]
        if rob:
            parts.append(f"robust frame {f * sum(rob) / len(rob):.0f}")
        rst = [fr.robust["stack"] for fr in run.frames if fr.robust]
        if rst:
            parts.append(f"robust frame stack {max(rst) + 256} B")
        print(f"{t} per call ({unit}, mean of {len(run.frames)} frames): " + ", ".join(parts))
    for t in runs:
        big, name = stack_usage_max(out_dir, t)
        print(f"{t}: largest single frame (-fstack-usage) {big} B in {name.split(':', 3)[-1] if name else '?'}")
    print("largest relative deviation: " + "; ".join(f"{t} {q} {v:.1e}" for (t, q), v in sorted(DEVIATION.items())))
    if problems:
        print(f"FAIL: {len(problems)} problem(s)")
        for p in problems[:50]:
            print("  " + p)
        return 1
    print("OK: every frame matches Python and the host build on every target")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
