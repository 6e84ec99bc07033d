"""Monte Carlo campaigns: a grid of experiments × trials, run resumably, locally or on Dask.

    from hullnav import campaign
    cfg = campaign.load("study.toml")          # or campaign.normalise(dict)
    campaign.run(cfg, "out/", workers=2)        # -> out/results.sqlite
    campaign.run(cfg, "out/", resume=True)      # only the missing trials

See docs/campaigns.md for the configuration, the seeding scheme and the store's schema.
"""

from .config import ConfigError, config_hash, expand, load, normalise
from .registry import register_trial, registered
from .runner import DEFAULT_DB, run
from .store import Store, StoreBusyError, StoreError
from .trial import trial_rng

__all__ = [
    "ConfigError",
    "Store",
    "StoreError",
    "StoreBusyError",
    "DEFAULT_DB",
    "config_hash",
    "expand",
    "load",
    "normalise",
    "register_trial",
    "registered",
    "run",
    "trial_rng",
]
