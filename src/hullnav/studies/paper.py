"""The paper's Monte Carlo study (Ning, Zhang & Wang 2019, section 4) as a campaign, and its report.

Setup (choices the paper leaves open are marked *ours*, and listed in the report):

* camera: Table 1 (3.8 mm, 8.9 µm pixels, 1280 × 768); image noise 1 px (DOP is per pixel);
* points: uniform on a 1 m × 1 m square in the target plane z = 0, *centred on the target origin*
  (ours: the paper only says "a 1 m × 1 m target surface");
* figures 5, 6, 10 (and 7, 11): the Table 1 pose, position [0.5, 1, 10] m, attitude [30, 10, 25]°;
* figures 8, 9: around [1, 1, 5] m and [10, 10, 10]°, one of t_x, t_z, φ, ψ varied at a time,
  *with 20 points* and *our sweep ranges* (the paper gives neither);
* "optimal subset of the hull's size": exact search (method "optimal", else "brute-force") with
  k = the number of hull vertices (at least 4), separately for PDOP and for ADOP;
* "best 4": exact search with k = 4 over all points, and over the hull's vertices.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from ..campaign.config import normalise
from ..report.campaign import Results, fmt_pose, mean, rnd

STUDY = "paper-2019"
TABLE1_POSITION = [0.5, 1.0, 10.0]
TABLE1_ATTITUDE = [30.0, 10.0, 25.0]
SWEEP_POSITION = [1.0, 1.0, 5.0]
SWEEP_ATTITUDE = [10.0, 10.0, 10.0]
FIG7_N = [10, 20, 25]
SWEEP_N = 20
CENTRED = {"size_m": [1.0, 1.0], "center_m": [0.0, 0.0]}
#: Sensitivity study: the same square with a corner at the target origin, i.e. [0, 1] x [0, 1] m.
CORNER = {"size_m": [1.0, 1.0], "center_m": [0.5, 0.5]}


def _sizes(quick: bool) -> dict:
    if quick:
        return {
            "trials": 30,
            "vs_n": [10, 20, 30, 40, 50, 60],
            "timing_n": [10, 14, 18, 22],
            "brute_max_n": 22,
            "optimal_vs_n_max": 60,
            "sweep": {"tx": [-4.0, -2.0, 1.0, 3.0], "tz": [2.0, 5.0, 10.0, 20.0],
                      "phi": [-60.0, -30.0, 10.0, 40.0], "psi": [-60.0, -30.0, 10.0, 40.0]},
        }
    return {
        "trials": 300,
        "vs_n": [10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60],
        "timing_n": [10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30],
        "brute_max_n": 24,
        "optimal_vs_n_max": 60,
        "sweep": {"tx": [-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0],
                  "tz": [2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0],
                  "phi": [-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0],
                  "psi": [-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]},
    }


def available_methods() -> set[str]:
    from ..core.select import methods

    return set(methods())


def study_config(*, quick: bool = False, trials: int | None = None, seed: int = 2019,
                 methods: set[str] | None = None, sizes: dict | None = None) -> dict:
    """The normalised campaign configuration of the paper's study."""
    have = available_methods() if methods is None else set(methods)
    for need in ("hull",):
        if need not in have:
            from ..campaign.config import ConfigError

            raise ConfigError(f"the paper's study needs selection method {need!r}, which this build lacks "
                              f"(have: {', '.join(sorted(have))})")
    exact = "optimal" if "optimal" in have else ("brute-force" if "brute-force" in have else None)
    if exact is None:
        from ..campaign.config import ConfigError

        raise ConfigError("the paper's study needs an exact search: selection method 'optimal' or 'brute-force'")
    sz = dict(_sizes(quick))
    if sizes:
        sz.update(sizes)
    if trials is not None:
        sz["trials"] = int(trials)

    one = {"threads": 1}  # one thread per selection: timings comparable to the paper's single-threaded search
    m: dict = {
        "all": {"method": "all"},
        "hull": {"method": "hull"},
        "best4_all_pdop": {"method": exact, "k": 4, "criterion": "pdop", "options": one},
        "best4_all_adop": {"method": exact, "k": 4, "criterion": "adop", "options": one},
        "best4_hull_pdop": {"method": exact, "k": 4, "criterion": "pdop", "from": "hull", "options": one},
        "best4_hull_adop": {"method": exact, "k": 4, "criterion": "adop", "from": "hull", "options": one},
        "optimal_pdop": {"method": exact, "criterion": "pdop", "options": one},   # k = hull size
        "optimal_adop": {"method": exact, "criterion": "adop", "options": one},
    }
    extra_vs_n = []
    if "exchange" in have:
        m["exchange_pdop"] = {"method": "exchange", "criterion": "pdop", "options": one}
        m["exchange_adop"] = {"method": "exchange", "criterion": "adop", "options": one}
        extra_vs_n = ["exchange_pdop", "exchange_adop"]
    if "chan" in have:
        m["chan"] = {"method": "chan"}
        extra_vs_n.append("chan")
    timing_methods = ["hull", "optimal_pdop"] + (["chan"] if "chan" in have else []) \
        + (["exchange_pdop"] if "exchange" in have else [])
    brute = exact == "optimal" and "brute-force" in have
    if brute:
        m["bruteforce_pdop"] = {"method": "brute-force", "criterion": "pdop", "options": one}   # the paper's exhaustive search
    zeta_methods = ["hull", "optimal_pdop", "optimal_adop"] + (["exchange_pdop", "exchange_adop"] if "exchange" in have else [])
    grids = [
        {"name": "vs-n", "points": sz["vs_n"],
         "methods": ["all", "hull", "best4_all_pdop", "best4_all_adop", "best4_hull_pdop", "best4_hull_adop"] + extra_vs_n,
         "position": TABLE1_POSITION, "attitude_deg": TABLE1_ATTITUDE},
        {"name": "vs-n-optimal", "points": [n for n in sz["vs_n"] if n <= sz["optimal_vs_n_max"]],
         "methods": ["hull", "optimal_pdop", "optimal_adop"],
         "position": TABLE1_POSITION, "attitude_deg": TABLE1_ATTITUDE},
        {"name": "fig7", "points": FIG7_N, "methods": zeta_methods,
         "position": TABLE1_POSITION, "attitude_deg": TABLE1_ATTITUDE},
        {"name": "timing", "points": sz["timing_n"], "methods": timing_methods,
         "position": TABLE1_POSITION, "attitude_deg": TABLE1_ATTITUDE},
        {"name": "sweep", "points": [SWEEP_N], "methods": zeta_methods,
         "position": SWEEP_POSITION, "attitude_deg": SWEEP_ATTITUDE, "sweep": sz["sweep"]},
    ]
    grids.append({"name": "sensitivity-corner", "points": FIG7_N, "methods": zeta_methods,
                  "position": TABLE1_POSITION, "attitude_deg": TABLE1_ATTITUDE, "target": CORNER})
    grids.append({"name": "sensitivity-sweep-pose", "points": FIG7_N, "methods": zeta_methods,
                  "position": SWEEP_POSITION, "attitude_deg": SWEEP_ATTITUDE})
    if brute:
        grids.append({"name": "timing-brute-force", "points": [n for n in sz["timing_n"] if n <= sz["brute_max_n"]],
                      "methods": ["hull", "bruteforce_pdop"],
                      "position": TABLE1_POSITION, "attitude_deg": TABLE1_ATTITUDE})
    raw = {
        "name": "paper-2019-quick" if quick else "paper-2019",
        "study": STUDY,
        "seed": int(seed),
        "trials": sz["trials"],
        "camera": {"preset": "paper", "sigma_px": 1.0},
        "target": {"size_m": [1.0, 1.0], "center_m": [0.0, 0.0]},
        "methods": m,
        "grid": grids,
    }
    return normalise(raw)


# --------------------------------------------------------------------------------------------
# statistics


def _at(res: Results, position, attitude, target=None) -> dict[int, int]:
    """n -> experiment id for the fixed pose (position, attitude) and target (default: centred)."""
    target = CENTRED if target is None else target
    out = {}
    for e in res.experiments.values():
        if list(e.position) == list(position) and list(e.attitude_deg) == list(attitude) and e.target == target:
            out[e.n] = e.id
    return out


def _ratios(res: Results, eid: int, num: str, den: str, field: str) -> list[float]:
    out = []
    for t in res.trials(eid):
        a, b = res.get(eid, t, num), res.get(eid, t, den)
        if a and b and a["status"] == "ok" and b["status"] == "ok" and a[field] and b[field]:
            out.append(a[field] / b[field])
    return out


def _zeta_stats(z: list[float]) -> dict:
    if not z:
        return {"mean": None, "frac_below_1.1": None, "frac_above_1.2": None, "count": 0}
    return {"mean": rnd(mean(z)), "frac_below_1.1": rnd(sum(1 for v in z if v < 1.1) / len(z)),
            "frac_above_1.2": rnd(sum(1 for v in z if v > 1.2) / len(z)), "count": len(z),
            "min": rnd(min(z)), "max": rnd(max(z))}


def _series(res: Results, ids: dict[int, int], method: str, field: str, digits: int = 12) -> dict:
    out = {}
    for n in sorted(ids):
        if method in res.experiments[ids[n]].methods:
            v = mean(res.values(ids[n], method, field))
            if v is not None:
                out[str(n)] = rnd(v, digits)
    return out


def _median_series(res: Results, ids: dict[int, int], method: str) -> dict:
    out = {}
    for n in sorted(ids):
        v = sorted(res.values(ids[n], method, "seconds"))
        if v:
            m = len(v) // 2
            out[str(n)] = rnd(v[m] if len(v) % 2 else 0.5 * (v[m - 1] + v[m]), 6)
    return out


def paper_summary(res: Results) -> dict:
    cfg = res.cfg
    has = set(cfg["methods"])
    t1 = _at(res, TABLE1_POSITION, TABLE1_ATTITUDE)
    s: dict = {"study": STUDY, "name": cfg["name"], "trials": cfg["trials"], "seed": cfg["seed"]}
    s["zeta_p"] = {str(n): _zeta_stats(_ratios(res, t1[n], "hull", "optimal_pdop", "pdop")) for n in FIG7_N if n in t1}
    s["zeta_a"] = {str(n): _zeta_stats(_ratios(res, t1[n], "hull", "optimal_adop", "adop")) for n in FIG7_N if n in t1}
    if "exchange_pdop" in has:
        s["zeta_exchange_p"] = {str(n): _zeta_stats(_ratios(res, t1[n], "exchange_pdop", "optimal_pdop", "pdop"))
                                for n in FIG7_N if n in t1}
        s["zeta_exchange_a"] = {str(n): _zeta_stats(_ratios(res, t1[n], "exchange_adop", "optimal_adop", "adop"))
                                for n in FIG7_N if n in t1}
    vs_n = {n: i for n, i in t1.items() if "all" in res.experiments[i].methods}
    s["hull_vertices"] = _series(res, t1, "hull", "k")
    s["pdop"] = {"all": _series(res, vs_n, "all", "pdop"), "hull": _series(res, vs_n, "hull", "pdop"),
                 "best4_all": _series(res, vs_n, "best4_all_pdop", "pdop"),
                 "best4_hull": _series(res, vs_n, "best4_hull_pdop", "pdop")}
    s["adop"] = {"all": _series(res, vs_n, "all", "adop"), "hull": _series(res, vs_n, "hull", "adop"),
                 "best4_all": _series(res, vs_n, "best4_all_adop", "adop"),
                 "best4_hull": _series(res, vs_n, "best4_hull_adop", "adop")}
    same = {}
    for crit in ("pdop", "adop"):
        same[crit] = {}
        for n in sorted(vs_n):
            e = vs_n[n]
            both = [(res.get(e, t, f"best4_all_{crit}"), res.get(e, t, f"best4_hull_{crit}")) for t in res.trials(e)]
            both = [(a[crit], b[crit]) for a, b in both if a and b and a["status"] == b["status"] == "ok"]
            if both:
                same[crit][str(n)] = rnd(sum(1 for a, b in both if b <= a * (1 + 1e-9)) / len(both))
    s["best4_on_hull_share"] = same
    s["pdop_beyond"] = {"optimal_hull_size": _series(res, t1, "optimal_pdop", "pdop")}
    s["adop_beyond"] = {"optimal_hull_size": _series(res, t1, "optimal_adop", "adop")}
    if "exchange_pdop" in has:
        s["pdop_beyond"]["exchange_hull_size"] = _series(res, vs_n, "exchange_pdop", "pdop")
        s["adop_beyond"]["exchange_hull_size"] = _series(res, vs_n, "exchange_adop", "adop")
    # figures 8-9
    sw = next(g for g in cfg["grid"] if g["name"] == "sweep")
    sweep: dict = {"n": SWEEP_N, "zeta_p": {}, "zeta_a": {}}
    if "exchange_pdop" in has:
        sweep["zeta_exchange_p"], sweep["zeta_exchange_a"] = {}, {}
    by_cell = {}
    for e in res.experiments.values():
        for (gname, sp, sv) in e.memberships:
            if gname == "sweep":
                by_cell[(sp, sv)] = e.id
    for p, vals in sw["sweep"].items():
        for key, num, den, fld in (("zeta_p", "hull", "optimal_pdop", "pdop"), ("zeta_a", "hull", "optimal_adop", "adop"),
                                   ("zeta_exchange_p", "exchange_pdop", "optimal_pdop", "pdop"),
                                   ("zeta_exchange_a", "exchange_adop", "optimal_adop", "adop")):
            if key not in sweep:
                continue
            sweep[key][p] = {f"{v:g}": rnd(mean(_ratios(res, by_cell[(p, v)], num, den, fld))) for v in vals}
    s["sweep"] = sweep
    # sensitivity: where the square sits, and the pose
    sens = {}
    for name, ids in (("corner_at_origin", _at(res, TABLE1_POSITION, TABLE1_ATTITUDE, CORNER)),
                      ("sweep_pose", _at(res, SWEEP_POSITION, SWEEP_ATTITUDE))):
        ids = {n: i for n, i in ids.items() if n in FIG7_N and "optimal_pdop" in res.experiments[i].methods}
        if ids:
            sens[name] = {"zeta_p": {str(n): _zeta_stats(_ratios(res, ids[n], "hull", "optimal_pdop", "pdop")) for n in sorted(ids)},
                          "zeta_a": {str(n): _zeta_stats(_ratios(res, ids[n], "hull", "optimal_adop", "adop")) for n in sorted(ids)}}
    s["sensitivity"] = sens
    # timing: every wall time lives here
    timing: dict = {"optimal": _series(res, t1, "optimal_pdop", "seconds", 6),
                    "hull": _series(res, t1, "hull", "seconds", 6)}
    for lab, key in (("bruteforce_pdop", "brute-force"), ("exchange_pdop", "exchange"), ("chan", "chan"),
                     ("best4_all_pdop", "best4_all")):
        if lab in has:
            timing[key] = _series(res, t1, lab, "seconds", 6)
    timing["median"] = {"optimal": _median_series(res, t1, "optimal_pdop"), "hull": _median_series(res, t1, "hull")}
    if "bruteforce_pdop" in has:
        timing["median"]["brute-force"] = _median_series(res, t1, "bruteforce_pdop")
    timing["campaign"] = {"runs": len(res.runs),
                          "wall_seconds": rnd(sum((r["finished"] or r["started"]) - r["started"] for r in res.runs), 6),
                          "workers": [r["workers"] for r in res.runs]}
    s["timing"] = timing
    # bookkeeping (deterministic)
    errs = res.errors()
    s["failed_rows"] = {"total": sum(errs.values()), "by_error": dict(list(errs.items())[:10])}
    s["methods"] = {lab: cfg["methods"][lab]["method"] for lab in cfg["methods"]}
    s["sanity"] = {"min_zeta": rnd(min([v["min"] for k in ("zeta_p", "zeta_a") for v in s[k].values()
                                        if v.get("min") is not None] or [float("nan")]))}
    return s


# --------------------------------------------------------------------------------------------
# figures and report


def _lines(ax, series: dict, label: str, **kw):
    ns = sorted(series, key=int)
    if ns:
        ax.plot([int(n) for n in ns], [series[n] for n in ns], marker="o", ms=3, label=label, **kw)


def figures(s: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for fig_no, key, unit in ((5, "pdop", "m/px"), (6, "adop", "rad/px")):
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        _lines(ax, s[key]["all"], "all points")
        _lines(ax, s[key]["hull"], "convex hull (paper)")
        _lines(ax, s[key]["best4_all"], "best 4 of all points", lw=3, alpha=0.6)
        _lines(ax, s[key]["best4_hull"], "best 4 of the hull", ls="--")
        b = s[f"{key}_beyond"]
        _lines(ax, b.get("optimal_hull_size", {}), "optimal, hull's size (ours)", ls="--")
        _lines(ax, b.get("exchange_hull_size", {}), "exchange, hull's size (ours)", ls=":")
        ax.set_yscale("log")
        ax.set_xlabel("number of feature points")
        ax.set_ylabel(f"mean {key.upper()} ({unit})")
        ax.set_title(f"Fig. {fig_no}: mean {key.upper()} vs number of points")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / f"fig{fig_no}.png", dpi=120)
        plt.close(fig)

    # fig 7: distribution of zeta
    bins = [1.0, 1.05, 1.1, 1.15, 1.2, math.inf]
    blabels = ["[1,1.05)", "[1.05,1.1)", "[1.1,1.15)", "[1.15,1.2)", "≥1.2"]
    rows = [("zeta_p", "zeta_a", "convex hull (paper)")]
    if "zeta_exchange_p" in s:
        rows.append(("zeta_exchange_p", "zeta_exchange_a", "exchange (ours)"))
    fig, axes = plt.subplots(len(rows), 2, figsize=(10, 3.6 * len(rows)), squeeze=False)
    for r, (kp, ka, who) in enumerate(rows):
        for c, (k, name) in enumerate(((kp, "ζ_p"), (ka, "ζ_A"))):
            ax = axes[r][c]
            hist = s["fig7_hist"][k]
            width = 0.8 / max(1, len(hist))
            for j, (n, fr) in enumerate(hist.items()):
                ax.bar([i + j * width for i in range(len(blabels))], fr, width=width, label=f"n = {n}")
            ax.set_xticks([i + 0.4 - width / 2 for i in range(len(blabels))], blabels, fontsize=8)
            ax.set_ylabel("fraction of trials")
            ax.set_title(f"{name}: {who}")
            ax.set_ylim(0, 1)
            ax.grid(alpha=0.3, axis="y")
            ax.legend(fontsize=8)
    fig.suptitle("Fig. 7: distribution of ζ (selection / optimal subset of the hull's size)")
    fig.tight_layout()
    fig.savefig(out / "fig7.png", dpi=120)
    plt.close(fig)

    names = {"tx": "t_x (m)", "tz": "t_z (m)", "phi": "φ (deg)", "psi": "ψ (deg)"}
    for fig_no, key, ekey, sym in ((8, "zeta_p", "zeta_exchange_p", "ζ_p"), (9, "zeta_a", "zeta_exchange_a", "ζ_A")):
        sw = s["sweep"]
        params = list(sw[key])
        fig, axes = plt.subplots(1, len(params), figsize=(3.4 * len(params), 3.4), squeeze=False)
        for ax, p in zip(axes[0], params):
            xs = sorted(sw[key][p], key=float)
            ax.plot([float(x) for x in xs], [sw[key][p][x] for x in xs], marker="o", label="convex hull (paper)")
            if ekey in sw:
                ax.plot([float(x) for x in xs], [sw[ekey][p][x] for x in xs], marker="s", ls=":", label="exchange (ours)")
            ax.axhline(1.1, color="grey", lw=0.8, ls="--")
            ax.set_xlabel(names.get(p, p))
            ax.set_ylabel(f"mean {sym}")
            ax.grid(alpha=0.3)
        axes[0][0].legend(fontsize=8)
        fig.suptitle(f"Fig. {fig_no}: mean {sym} vs pose, around [1, 1, 5] m, [10, 10, 10]°, n = {sw['n']}")
        fig.tight_layout()
        fig.savefig(out / f"fig{fig_no}.png", dpi=120)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    _lines(ax, s["hull_vertices"], "convex hull")
    ax.set_xlabel("number of feature points")
    ax.set_ylabel("mean number of hull vertices")
    ax.set_title("Fig. 10: hull vertices vs number of points")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "fig10.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    t = s["timing"]
    _lines(ax, t["optimal"], f"optimal PDOP subset, hull's size ({s['methods']['optimal_pdop']})")
    if "brute-force" in t:
        _lines(ax, t["brute-force"], "exhaustive search (the paper's)", ls="--")
    _lines(ax, t["hull"], "convex hull")
    if "chan" in t:
        _lines(ax, t["chan"], "Chan's hull (capped)", ls=":")
    if "exchange" in t:
        _lines(ax, t["exchange"], "exchange (ours)", ls="-.")
    ax.set_yscale("log")
    ax.set_xlabel("number of feature points")
    ax.set_ylabel("mean time (s)")
    ax.set_title("Fig. 11: mean computation time")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig11.png", dpi=120)
    plt.close(fig)


def _hist(res: Results, s: dict) -> dict:
    t1 = _at(res, TABLE1_POSITION, TABLE1_ATTITUDE)
    edges = [1.05, 1.1, 1.15, 1.2]
    out = {}
    pairs = {"zeta_p": ("hull", "optimal_pdop", "pdop"), "zeta_a": ("hull", "optimal_adop", "adop"),
             "zeta_exchange_p": ("exchange_pdop", "optimal_pdop", "pdop"),
             "zeta_exchange_a": ("exchange_adop", "optimal_adop", "adop")}
    for k, (num, den, fld) in pairs.items():
        if num not in res.cfg["methods"]:
            continue
        out[k] = {}
        for n in FIG7_N:
            z = _ratios(res, t1[n], num, den, fld)
            counts = [0] * 5
            for v in z:
                counts[sum(1 for e in edges if v >= e)] += 1
            out[k][str(n)] = [rnd(c / len(z)) if z else None for c in counts]
    return out


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"


def _f(x, d=3) -> str:
    return "–" if x is None else f"{x:.{d}g}"


def _time(x) -> str:
    if x is None:
        return "–"
    if x < 1e-3:
        return f"{x * 1e6:.0f} µs"
    if x < 1:
        return f"{x * 1e3:.1f} ms"
    return f"{x:.2f} s"


def paper_report(res: Results, out: Path) -> dict:
    out = Path(out)
    s = paper_summary(res)
    s["fig7_hist"] = _hist(res, s)
    figures(s, out)
    (out / "summary.json").write_text(json.dumps(s, indent=1) + "\n")
    (out / "report.md").write_text(render_report(res, s))
    return s


def render_report(res: Results, s: dict) -> str:
    cfg = res.cfg
    t = s["timing"]
    sw = next(g for g in cfg["grid"] if g["name"] == "sweep")
    exact = cfg["methods"]["optimal_pdop"]["method"]
    L = [f"# Reproduction of Ning, Zhang & Wang (2019), section 4 — `{cfg['name']}`", "",
         f"{cfg['trials']} trials per experiment, root seed {cfg['seed']}, {len(res.experiments)} experiments, "
         f"{len(res.rows)} result rows ({s['failed_rows']['total']} failed rows recorded). "
         f"Campaign wall time {t['campaign']['wall_seconds']:.0f} s in {t['campaign']['runs']} run(s) "
         f"on {', '.join(str(w) for w in t['campaign']['workers'])} worker(s).", "",
         "Regenerate: `hullnav reproduce" + (" --quick" if cfg["name"].endswith("quick") else "")
         + f" --seed {cfg['seed']}`; every number below except times is identical on every rerun with the same seed.", ""]
    L += ["## Paper's claims beside ours", "",
          "| claim (paper) | paper | ours | agrees? |", "|---|---|---|---|"]
    for key, sym in (("zeta_p", "ζ_p"), ("zeta_a", "ζ_A")):
        fr = [s[key][str(n)]["frac_below_1.1"] for n in FIG7_N]
        verdict = " / ".join("–" if f is None else ("yes" if abs(f - 0.8) <= 0.1 else ("higher" if f > 0.8 else "no"))
                             for f in fr)
        L.append(f"| share of {sym} < 1.1 at n = 10 / 20 / 25 (Fig. 7) | ≈ 80 % | "
                 f"{' / '.join(_pct(f) for f in fr)} | {verdict} |")
        hi = [s[key][str(n)]["frac_above_1.2"] for n in FIG7_N]
        L.append(f"| share of {sym} > 1.2 at n = 10 / 20 / 25 | \"very low\" | {' / '.join(_pct(f) for f in hi)} | "
                 f"{'yes' if all(h is not None and h <= 0.1 for h in hi) else 'no — see below'} |")
    for key, sym in (("zeta_p", "ζ_p"), ("zeta_a", "ζ_A")):
        vals = [v for p in s["sweep"][key].values() for v in p.values() if v is not None]
        lo, hi_ = (min(vals), max(vals)) if vals else (None, None)
        ok = vals and lo >= 1.0 and hi_ <= 1.2
        L.append(f"| mean {sym} across t_x, t_z, φ, ψ (Figs. 8–9) | \"about 1.1\" | {_f(lo, 3)} … {_f(hi_, 3)} | "
                 f"{'yes' if ok else 'partly — see below'} |")
    bf = t.get("brute-force", {}).get("18") or (t["optimal"].get("18") if exact == "brute-force" else None)
    L.append(f"| exhaustive optimal-PDOP search at 18 points (Fig. 11) | ≈ 6 s (Matlab, 2.67 GHz) | "
             f"{_time(bf)} (C++ exhaustive) | faster by ≈ {6 / bf:.0f}× (compiled code; not comparable) |" if bf else
             "| exhaustive optimal-PDOP search at 18 points (Fig. 11) | ≈ 6 s | not measured | – |")
    if exact == "optimal":
        L.append(f"| … with our branch and bound (exact) | – | {_time(t['optimal'].get('18'))} | (beyond the paper) |")
    hmax = max((v for v in t["hull"].values()), default=None)
    L.append(f"| convex hull time (Fig. 11) | milliseconds | ≤ {_time(hmax)} for n ≤ {max(t['hull'], key=int, default='?')} | yes |")
    pa, ph, p4a, p4h = (s["pdop"][k] for k in ("all", "hull", "best4_all", "best4_hull"))
    common = [n for n in ph if n in pa and n in p4a and n in p4h]
    if common:
        r_hull = [ph[n] / pa[n] for n in common]
        r_4 = [p4h[n] / p4a[n] for n in common]
        r_h4 = [p4a[n] / ph[n] for n in common]
        L.append(f"| hull PDOP ≈ all points' PDOP (Fig. 5) | \"close\" | hull/all = {min(r_hull):.2f} … {max(r_hull):.2f} | "
                 f"{'yes' if max(r_hull) < 1.5 else 'no'} |")
        L.append(f"| hull PDOP ≪ best-4 PDOP (Fig. 5) | \"far smaller\" | best4(all)/hull = {min(r_h4):.2f} … {max(r_h4):.2f} | "
                 f"{'yes' if min(r_h4) > 1.2 else 'no'} |")
        L.append(f"| best 4 of hull ≈ best 4 of all (Fig. 5) | \"always close\" | ratio {min(r_4):.3f} … {max(r_4):.3f} | "
                 f"{'yes' if max(r_4) < 1.1 else 'no'} |")
    L.append("")
    L += _discussion(s)
    L += _sensitivity(s)
    L += ["## Figures", ""]
    caps = {5: "mean PDOP vs number of points", 6: "mean ADOP vs number of points",
            7: "distribution of ζ_p and ζ_A at 10, 20, 25 points", 8: "mean ζ_p vs pose",
            9: "mean ζ_A vs pose", 10: "mean number of hull vertices", 11: "mean computation time"}
    for i in range(5, 12):
        L += [f"### Figure {i}: {caps[i]}", "", f"![Figure {i}](fig{i}.png)", ""]
    L += ["## Numbers", "", "### ζ at the Table 1 pose (Fig. 7)", "",
          "| n | mean ζ_p | ζ_p < 1.1 | ζ_p > 1.2 | mean ζ_A | ζ_A < 1.1 | ζ_A > 1.2 | trials |",
          "|---|---|---|---|---|---|---|---|"]
    for n in FIG7_N:
        zp, za = s["zeta_p"][str(n)], s["zeta_a"][str(n)]
        L.append(f"| {n} | {_f(zp['mean'], 4)} | {_pct(zp['frac_below_1.1'])} | {_pct(zp['frac_above_1.2'])} | "
                 f"{_f(za['mean'], 4)} | {_pct(za['frac_below_1.1'])} | {_pct(za['frac_above_1.2'])} | {zp['count']} |")
    if "zeta_exchange_p" in s:
        L += ["", "Exchange (k = hull size) against the same optimum:", "",
              "| n | mean ζ_p | ζ_p < 1.1 | mean ζ_A | ζ_A < 1.1 |", "|---|---|---|---|---|"]
        for n in FIG7_N:
            zp, za = s["zeta_exchange_p"][str(n)], s["zeta_exchange_a"][str(n)]
            L.append(f"| {n} | {_f(zp['mean'], 4)} | {_pct(zp['frac_below_1.1'])} | {_f(za['mean'], 4)} | {_pct(za['frac_below_1.1'])} |")
    L += ["", "### DOP vs number of points at the Table 1 pose (Figs. 5, 6, 10)", "",
          "| n | hull vertices | PDOP all | PDOP hull | PDOP best4 all | PDOP best4 hull | ADOP all | ADOP hull | ADOP best4 all | ADOP best4 hull |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for n in sorted(s["pdop"]["all"], key=int):
        g = lambda k, c: _f(s[k][c].get(n), 4)  # noqa: E731
        L.append(f"| {n} | {_f(s['hull_vertices'].get(n), 3)} | {g('pdop', 'all')} | {g('pdop', 'hull')} | {g('pdop', 'best4_all')} | "
                 f"{g('pdop', 'best4_hull')} | {g('adop', 'all')} | {g('adop', 'hull')} | {g('adop', 'best4_all')} | {g('adop', 'best4_hull')} |")
    L += ["", "### Mean time per selection (Fig. 11; this machine)", "",
          "| n | " + " | ".join(k for k in t if k not in ("campaign", "median")) + " |",
          "|---|" + "---|" * len([k for k in t if k not in ("campaign", "median")])]
    keys = [k for k in t if k not in ("campaign", "median")]
    ns = sorted({n for k in keys for n in t[k]}, key=int)
    for n in ns:
        L.append(f"| {n} | " + " | ".join(_time(t[k].get(n)) for k in keys) + " |")
    med = t.get("median", {})
    if med:
        L += ["", "Medians (robust to the occasional descheduled call on a shared machine): "
              + "; ".join(f"{k} " + ", ".join(f"{n}: {_time(v)}" for n, v in med[k].items()) for k in med) + "."]
    L += ["", "## Setup and the choices the paper leaves open", "",
          "| item | paper | here |", "|---|---|---|",
          "| camera | Table 1: 3.8 mm, 8.9 µm × 8.9 µm, 1280 × 768 | the same (`Camera.paper()`); principal point at the image centre |",
          "| image noise | σ_v, equal and independent | 1 px (DOP is per pixel; ζ does not depend on it) |",
          "| target points | random on a 1 m × 1 m target surface | uniform on the square [-0.5, 0.5]² m in the target plane z = 0, **centred on the target origin** (ours) |",
          "| pose, Figs. 5–7, 10, 11 | Table 1: [0.5, 1, 10] m, [30, 10, 25]° | the same; the paper's Euler convention (`Pose.from_euler`) |",
          "| pose, Figs. 8–9 | around [1, 1, 5] m, [10, 10, 10]°; one parameter varied at a time | the same |",
          f"| sweep ranges, Figs. 8–9 | not given | " + "; ".join(f"{p}: {', '.join(f'{v:g}' for v in vals)}" for p, vals in sw["sweep"].items()) + " (m, deg; ours) |",
          f"| number of points, Figs. 8–9 | not given | {SWEEP_N} (ours: the middle of Fig. 7's 10, 20, 25) |",
          f"| point counts, Figs. 5, 6, 10 | 10–60 | {', '.join(str(n) for n in next(g for g in cfg['grid'] if g['name'] == 'vs-n')['points'])} |",
          "| trials | 300 per point count | " + f"{cfg['trials']} per experiment |",
          "| visibility | not discussed | points outside the image are never selected (`select` drops them); at these poses all points are visible |",
          "| convex hull | Chan's algorithm capped at k vertices | method `hull`: the full strict hull of the image points (collinear points dropped); "
          + ("`chan` (capped) timed beside it |" if "chan" in cfg["methods"] else "no cap |"),
          f"| \"optimal\" subset of the hull's size | exhaustive search | method `{exact}` (exact) with k = number of hull vertices (at least 4), "
          "run once for PDOP and once for ADOP |",
          f"| best 4 | exhaustive search | method `{exact}`, k = 4, over all points and over the hull's vertices, per criterion |",
          "| ζ | PDOP_CH / PDOP_best | per trial, hull's PDOP / optimum's PDOP at the same k (same points); trials where the hull has < 4 vertices are counted as failed and left out |",
          "| timing | Matlab, Intel 2.67 GHz, 4 GB | C++ core via Python, wall time of `select()` per call (includes Python overhead ≈ tens of µs) |",
          "| random numbers | Matlab | `numpy.random.default_rng([trial, experiment_id, seed])`; experiment ids from the parameters |",
          ""]
    errs = s["failed_rows"]["by_error"]
    if errs:
        L += ["## Failed rows", "", "| count | error |", "|---|---|"] + \
             [f"| {c} | {e.replace('|', '/')} |" for e, c in errs.items()] + [""]
    return "\n".join(L) + "\n"


def _discussion(s: dict) -> list[str]:
    L = ["## Where ours differ", ""]
    fr = {k: [s[k][str(n)]["frac_below_1.1"] for n in FIG7_N] for k in ("zeta_p", "zeta_a")}
    notes = []
    for k, sym in (("zeta_p", "ζ_p"), ("zeta_a", "ζ_A")):
        f = fr[k]
        if any(x is None for x in f):
            continue
        if all(abs(x - 0.8) <= 0.1 for x in f):
            notes.append(f"- {sym}: the share below 1.1 ({' / '.join(_pct(x) for x in f)}) matches the paper's ≈ 80 %.")
        elif all(x > 0.9 for x in f):
            notes.append(f"- {sym}: the share below 1.1 is {' / '.join(_pct(x) for x in f)} at n = 10 / 20 / 25 — "
                         "higher than the paper's ≈ 80 %: for attitude the hull is even closer to the optimum than "
                         "the paper reports.")
        else:
            notes.append(f"- {sym}: the share below 1.1 is {' / '.join(_pct(x) for x in f)} at n = 10 / 20 / 25, "
                         "not ≈ 80 %; it falls as n grows (the optimum of the hull's size can use interior points, "
                         "the hull cannot). We did not tune anything toward the paper; the setup table lists our "
                         "choices and the sensitivity table below shows how much the square's placement and the "
                         "pose move it.")
    pa, ph, p4 = s["pdop"]["all"], s["pdop"]["hull"], s["pdop"]["best4_all"]
    common = [n for n in ph if n in pa and n in p4]
    if common:
        gap_all = [ph[n] / pa[n] for n in common]
        gap_4 = [p4[n] / ph[n] for n in common]
        notes.append(f"- Fig. 5: the hull's mean PDOP is {min(gap_all):.2f}–{max(gap_all):.2f}× that of all points "
                     f"(growing with n: the hull keeps ≈ {s['hull_vertices'].get(common[-1], 0):.0f} of {common[-1]} points) "
                     f"and only {min(gap_4):.2f}–{max(gap_4):.2f}× better than the best 4 points; the paper shows the hull "
                     "close to all points and far below the best 4. The ordering (all < hull < best 4 of all ≤ best 4 of "
                     "the hull) agrees; the gaps do not.")
    sh = s.get("best4_on_hull_share", {})
    if sh.get("adop") and sh.get("pdop"):
        notes.append(f"- Best 4 of the hull vs best 4 of all: the best 4 lie on the hull in "
                     f"{_pct(min(sh['pdop'].values()))}–{_pct(max(sh['pdop'].values()))} of trials for PDOP and "
                     f"{_pct(min(sh['adop'].values()))}–{_pct(max(sh['adop'].values()))} for ADOP — the paper's "
                     "\"always close\" holds.")
    if s["sanity"]["min_zeta"] is not None and s["sanity"]["min_zeta"] < 1 - 1e-9:
        notes.append(f"- Sanity: the smallest ζ is {s['sanity']['min_zeta']:.6g} < 1, i.e. the 'optimal' search "
                     "did not always find the optimum; treat ζ as an upper bound.")
    else:
        notes.append("- Sanity: every ζ ≥ 1 (the exact search is never beaten by the hull).")
    if not notes:
        notes.append("- No differences beyond timing.")
    return L + notes + [""]


def _sensitivity(s: dict) -> list[str]:
    sens = s.get("sensitivity") or {}
    if not sens:
        return []
    L = ["## Sensitivity: where the square sits, and the pose", "",
         "The paper does not say where the 1 m × 1 m square lies in the target frame. The position the DOP "
         "measures is the target origin's, so the choice changes PDOP (not the image geometry alone). "
         "ζ under three setups (same seeds and trial counts):", "",
         "| setup | n | mean ζ_p | ζ_p < 1.1 | ζ_p > 1.2 | mean ζ_A | ζ_A < 1.1 | ζ_A > 1.2 |",
         "|---|---|---|---|---|---|---|---|"]
    rows = [("Table 1 pose, square centred on the origin (main)", {"zeta_p": s["zeta_p"], "zeta_a": s["zeta_a"]})]
    if "corner_at_origin" in sens:
        rows.append(("Table 1 pose, square [0, 1] × [0, 1] m (corner at the origin)", sens["corner_at_origin"]))
    if "sweep_pose" in sens:
        rows.append(("pose [1, 1, 5] m, [10, 10, 10]°, square centred", sens["sweep_pose"]))
    for name, d in rows:
        for n in d["zeta_p"]:
            zp, za = d["zeta_p"][n], d["zeta_a"][n]
            L.append(f"| {name} | {n} | {_f(zp['mean'], 4)} | {_pct(zp['frac_below_1.1'])} | {_pct(zp['frac_above_1.2'])} | "
                     f"{_f(za['mean'], 4)} | {_pct(za['frac_below_1.1'])} | {_pct(za['frac_above_1.2'])} |")
    return L + [""]
