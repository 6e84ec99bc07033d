"""The paper's Monte Carlo study (Ning, Zhang & Wang 2019, section 4) as a campaign configuration.

Its statistics are in :mod:`hullnav.studies.paper_stats`, its report (markdown, figures) in
:mod:`hullnav.report.paper`.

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

from ..campaign.config import normalise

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
            "sweep": {
                "tx": [-4.0, -2.0, 1.0, 3.0],
                "tz": [2.0, 5.0, 10.0, 20.0],
                "phi": [-60.0, -30.0, 10.0, 40.0],
                "psi": [-60.0, -30.0, 10.0, 40.0],
            },
        }
    return {
        "trials": 300,
        "vs_n": [10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60],
        "timing_n": [10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30],
        "brute_max_n": 24,
        "optimal_vs_n_max": 60,
        "sweep": {
            "tx": [-4.0, -3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0],
            "tz": [2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0],
            "phi": [-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0],
            "psi": [-60.0, -50.0, -40.0, -30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0],
        },
    }


def available_methods() -> set[str]:
    from ..core.select import methods

    return set(methods())


def study_config(
    *,
    quick: bool = False,
    trials: int | None = None,
    seed: int = 2019,
    methods: set[str] | None = None,
    sizes: dict | None = None,
) -> dict:
    """The normalised campaign configuration of the paper's study."""
    have = available_methods() if methods is None else set(methods)
    for need in ("hull",):
        if need not in have:
            from ..campaign.config import ConfigError

            raise ConfigError(
                f"the paper's study needs selection method {need!r}, which this build lacks "
                f"(have: {', '.join(sorted(have))})"
            )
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
    # the paper's reference is the exact optimum: branch and bound with gap_tol = 0 (proven exact)
    ex = {"threads": 1, "gap_tol": 0.0} if exact == "optimal" else one
    m: dict = {
        "all": {"method": "all"},
        "hull": {"method": "hull"},
        "best4_all_pdop": {"method": exact, "k": 4, "criterion": "pdop", "options": ex},
        "best4_all_adop": {"method": exact, "k": 4, "criterion": "adop", "options": ex},
        "best4_hull_pdop": {"method": exact, "k": 4, "criterion": "pdop", "from": "hull", "options": ex},
        "best4_hull_adop": {"method": exact, "k": 4, "criterion": "adop", "from": "hull", "options": ex},
        "optimal_pdop": {"method": exact, "criterion": "pdop", "options": ex},  # k = hull size
        "optimal_adop": {"method": exact, "criterion": "adop", "options": ex},
    }
    extra_vs_n = []
    if "exchange" in have:
        m["exchange_pdop"] = {"method": "exchange", "criterion": "pdop", "options": one}
        m["exchange_adop"] = {"method": "exchange", "criterion": "adop", "options": one}
        extra_vs_n = ["exchange_pdop", "exchange_adop"]
    if "chan" in have:
        m["chan"] = {"method": "chan"}
        extra_vs_n.append("chan")
    timing_methods = (
        ["hull", "optimal_pdop"]
        + (["chan"] if "chan" in have else [])
        + (["exchange_pdop"] if "exchange" in have else [])
    )
    brute = exact == "optimal" and "brute-force" in have
    if brute:
        m["bruteforce_pdop"] = {
            "method": "brute-force",
            "criterion": "pdop",
            "options": one,
        }  # the paper's exhaustive search
    zeta_methods = ["hull", "optimal_pdop", "optimal_adop"] + (
        ["exchange_pdop", "exchange_adop"] if "exchange" in have else []
    )
    grids = [
        {
            "name": "vs-n",
            "points": sz["vs_n"],
            "methods": ["all", "hull", "best4_all_pdop", "best4_all_adop", "best4_hull_pdop", "best4_hull_adop"]
            + extra_vs_n,
            "position": TABLE1_POSITION,
            "attitude_deg": TABLE1_ATTITUDE,
        },
        {
            "name": "vs-n-optimal",
            "points": [n for n in sz["vs_n"] if n <= sz["optimal_vs_n_max"]],
            "methods": ["hull", "optimal_pdop", "optimal_adop"],
            "position": TABLE1_POSITION,
            "attitude_deg": TABLE1_ATTITUDE,
        },
        {
            "name": "fig7",
            "points": FIG7_N,
            "methods": zeta_methods,
            "position": TABLE1_POSITION,
            "attitude_deg": TABLE1_ATTITUDE,
        },
        {
            "name": "timing",
            "points": sz["timing_n"],
            "methods": timing_methods,
            "position": TABLE1_POSITION,
            "attitude_deg": TABLE1_ATTITUDE,
        },
        {
            "name": "sweep",
            "points": [SWEEP_N],
            "methods": zeta_methods,
            "position": SWEEP_POSITION,
            "attitude_deg": SWEEP_ATTITUDE,
            "sweep": sz["sweep"],
        },
    ]
    grids.append(
        {
            "name": "sensitivity-corner",
            "points": FIG7_N,
            "methods": zeta_methods,
            "position": TABLE1_POSITION,
            "attitude_deg": TABLE1_ATTITUDE,
            "target": CORNER,
        }
    )
    grids.append(
        {
            "name": "sensitivity-sweep-pose",
            "points": FIG7_N,
            "methods": zeta_methods,
            "position": SWEEP_POSITION,
            "attitude_deg": SWEEP_ATTITUDE,
        }
    )
    if brute:
        grids.append(
            {
                "name": "timing-brute-force",
                "points": [n for n in sz["timing_n"] if n <= sz["brute_max_n"]],
                "methods": ["hull", "bruteforce_pdop"],
                "position": TABLE1_POSITION,
                "attitude_deg": TABLE1_ATTITUDE,
            }
        )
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
