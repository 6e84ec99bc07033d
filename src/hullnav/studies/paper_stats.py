"""The paper study's statistics, from a campaign store's :class:`~hullnav.campaign.results.Results`.

Numbers only (JSON-ready dicts); the report and figures are :mod:`hullnav.report.paper`.
"""

from __future__ import annotations

from ..campaign.results import Results, mean, rnd
from .paper import (
    CENTRED,
    CORNER,
    FIG7_N,
    STUDY,
    SWEEP_ATTITUDE,
    SWEEP_N,
    SWEEP_POSITION,
    TABLE1_ATTITUDE,
    TABLE1_POSITION,
)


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
    return {
        "mean": rnd(mean(z)),
        "frac_below_1.1": rnd(sum(1 for v in z if v < 1.1) / len(z)),
        "frac_above_1.2": rnd(sum(1 for v in z if v > 1.2) / len(z)),
        "count": len(z),
        "min": rnd(min(z)),
        "max": rnd(max(z)),
    }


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
        s["zeta_exchange_p"] = {
            str(n): _zeta_stats(_ratios(res, t1[n], "exchange_pdop", "optimal_pdop", "pdop")) for n in FIG7_N if n in t1
        }
        s["zeta_exchange_a"] = {
            str(n): _zeta_stats(_ratios(res, t1[n], "exchange_adop", "optimal_adop", "adop")) for n in FIG7_N if n in t1
        }
    vs_n = {n: i for n, i in t1.items() if "all" in res.experiments[i].methods}
    s["hull_vertices"] = _series(res, t1, "hull", "k")
    s["pdop"] = {
        "all": _series(res, vs_n, "all", "pdop"),
        "hull": _series(res, vs_n, "hull", "pdop"),
        "best4_all": _series(res, vs_n, "best4_all_pdop", "pdop"),
        "best4_hull": _series(res, vs_n, "best4_hull_pdop", "pdop"),
    }
    s["adop"] = {
        "all": _series(res, vs_n, "all", "adop"),
        "hull": _series(res, vs_n, "hull", "adop"),
        "best4_all": _series(res, vs_n, "best4_all_adop", "adop"),
        "best4_hull": _series(res, vs_n, "best4_hull_adop", "adop"),
    }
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
        for gname, sp, sv in e.memberships:
            if gname == "sweep":
                by_cell[(sp, sv)] = e.id
    for p, vals in sw["sweep"].items():
        for key, num, den, fld in (
            ("zeta_p", "hull", "optimal_pdop", "pdop"),
            ("zeta_a", "hull", "optimal_adop", "adop"),
            ("zeta_exchange_p", "exchange_pdop", "optimal_pdop", "pdop"),
            ("zeta_exchange_a", "exchange_adop", "optimal_adop", "adop"),
        ):
            if key not in sweep:
                continue
            sweep[key][p] = {f"{v:g}": rnd(mean(_ratios(res, by_cell[(p, v)], num, den, fld))) for v in vals}
    s["sweep"] = sweep
    # sensitivity: where the square sits, and the pose
    sens = {}
    for name, ids in (
        ("corner_at_origin", _at(res, TABLE1_POSITION, TABLE1_ATTITUDE, CORNER)),
        ("sweep_pose", _at(res, SWEEP_POSITION, SWEEP_ATTITUDE)),
    ):
        ids = {n: i for n, i in ids.items() if n in FIG7_N and "optimal_pdop" in res.experiments[i].methods}
        if ids:
            sens[name] = {
                "zeta_p": {
                    str(n): _zeta_stats(_ratios(res, ids[n], "hull", "optimal_pdop", "pdop")) for n in sorted(ids)
                },
                "zeta_a": {
                    str(n): _zeta_stats(_ratios(res, ids[n], "hull", "optimal_adop", "adop")) for n in sorted(ids)
                },
            }
    s["sensitivity"] = sens
    # timing: every wall time lives here
    timing: dict = {
        "optimal": _series(res, t1, "optimal_pdop", "seconds", 6),
        "hull": _series(res, t1, "hull", "seconds", 6),
    }
    for lab, key in (
        ("bruteforce_pdop", "brute-force"),
        ("exchange_pdop", "exchange"),
        ("chan", "chan"),
        ("best4_all_pdop", "best4_all"),
    ):
        if lab in has:
            timing[key] = _series(res, t1, lab, "seconds", 6)
    timing["median"] = {"optimal": _median_series(res, t1, "optimal_pdop"), "hull": _median_series(res, t1, "hull")}
    if "bruteforce_pdop" in has:
        timing["median"]["brute-force"] = _median_series(res, t1, "bruteforce_pdop")
    timing["campaign"] = {
        "runs": len(res.runs),
        "wall_seconds": rnd(sum((r["finished"] or r["started"]) - r["started"] for r in res.runs), 6),
        "workers": [r["workers"] for r in res.runs],
    }
    s["timing"] = timing
    # bookkeeping (deterministic)
    errs = res.errors()
    s["failed_rows"] = {"total": sum(errs.values()), "by_error": dict(list(errs.items())[:10])}
    s["methods"] = {lab: cfg["methods"][lab]["method"] for lab in cfg["methods"]}
    s["sanity"] = {
        "min_zeta": rnd(
            min(
                [v["min"] for k in ("zeta_p", "zeta_a") for v in s[k].values() if v.get("min") is not None]
                or [float("nan")]
            )
        )
    }
    return s


def fig7_hist(res: Results) -> dict:
    """Fig. 7's histograms: the share of trials per zeta bin [1, 1.05, 1.1, 1.15, 1.2, inf) per n."""
    t1 = _at(res, TABLE1_POSITION, TABLE1_ATTITUDE)
    edges = [1.05, 1.1, 1.15, 1.2]
    out = {}
    pairs = {
        "zeta_p": ("hull", "optimal_pdop", "pdop"),
        "zeta_a": ("hull", "optimal_adop", "adop"),
        "zeta_exchange_p": ("exchange_pdop", "optimal_pdop", "pdop"),
        "zeta_exchange_a": ("exchange_adop", "optimal_adop", "adop"),
    }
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
