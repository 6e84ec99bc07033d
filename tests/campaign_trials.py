"""Test-only campaign trials (no geometry): for the engine's tests and benchmarks.

Not part of the package: a campaign names it as ``"campaign_trials:synthetic_trial"`` with tests/
on the path (conftest puts it on ``sys.path`` and ``PYTHONPATH``, so worker processes find it too).
"""

from __future__ import annotations

import os
import time

import numpy as np


def synthetic_trial(cfg: dict, exp: dict, trial: int, rng: np.random.Generator) -> list[dict]:
    """Numbers drawn from the trial's generator; method options steer it for tests:
    ``sleep`` (seconds per trial), ``fail_every`` (record an error on trials t % N == 0),
    ``crash_file`` + ``crash_trial`` (the first process to reach that trial creates the file and
    dies with os._exit — a dead worker)."""
    out = []
    for label in exp["methods"]:
        o = cfg["methods"][label]["options"]
        if "crash_file" in o and trial == o.get("crash_trial", 0):
            try:
                fd = os.open(o["crash_file"], os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                pass
            else:
                os.close(fd)
                os._exit(17)
        if o.get("sleep"):
            time.sleep(float(o["sleep"]))
        x = rng.random(3)
        if o.get("fail_every") and trial % int(o["fail_every"]) == 0:
            out.append({"method": label, "status": "error", "error": f"synthetic failure at trial {trial}"})
            continue
        out.append(
            {
                "method": label,
                "status": "ok",
                "k": int(exp["n"]),
                "n_visible": int(exp["n"]),
                "pdop": float(x[0]),
                "adop": float(x[1]),
                "gdop": float(x[2]),
                "value": float(x[0]),
                "seconds": 1e-6,
            }
        )
    return out


# A campaign file may only name registered trial functions (hullnav.campaign.registry): register this
# one for the tests and benchmarks that import this module (conftest does, and the CLI subprocesses).
from hullnav.campaign import register_trial  # noqa: E402

register_trial(synthetic_trial)


def broken_trial(cfg: dict, exp: dict, trial: int, rng: np.random.Generator) -> list[dict]:
    """A trial function with a bug: every trial raises (recorded as error rows)."""
    raise TypeError("broken_trial: a bug in a trial function")


register_trial(broken_trial)
