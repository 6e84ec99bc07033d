"""The trial functions a campaign may run.

A campaign file is data: its ``trial = "module:function"`` names a *registered* trial function,
never an arbitrary one (``trial = "os:system"`` is refused before anything is imported).  Registered
are the project's own (:data:`BUILTIN`), functions registered in Python with :func:`register_trial`,
and functions an installed package declares under the entry-point group ``hullnav.trials``::

    [project.entry-points."hullnav.trials"]
    my_trial = "mypkg.trials:my_trial"      # a TOML file then says trial = "mypkg.trials:my_trial"

A registration may carry ``check(cfg)``, called with the normalised configuration before the first
trial, which raises :class:`~hullnav.campaign.config.ConfigError` for methods or options the trial
function cannot run (the built-in selection trial checks every method and option against
:func:`hullnav.select`'s own argument check).

Worker processes re-import a registered function by its name (``module:qualname``), so a name is
only ever imported after the parent process has accepted it.
"""

from __future__ import annotations

from collections.abc import Callable

#: The campaign layer's own trial function (higher layers register theirs: hullnav.studies.validate
#: registers ``hullnav.studies.validate:validation_trial`` when it is imported).
BUILTIN = ("hullnav.campaign.trial:selection_trial",)

_REGISTERED: dict[str, Callable | None] = {}  # name -> check (or None)
ENTRY_POINT_GROUP = "hullnav.trials"


def name_of(fn: Callable) -> str:
    return f"{fn.__module__}:{fn.__qualname__}"


def register_trial(fn: Callable, *, check: Callable | None = None) -> str:
    """Allow campaigns to run ``fn(cfg, exp, trial, rng) -> list[dict]``; returns the name a
    campaign file uses for it (``"module:qualname"``, which worker processes import)."""
    if not callable(fn):
        from .errors import ConfigError

        raise ConfigError(f"register_trial: {fn!r} is not callable")
    name = name_of(fn)
    if "<" in name:  # lambdas and local functions cannot be imported by a worker
        from .errors import ConfigError

        raise ConfigError(f"register_trial: {name} is not importable by name (define it at module level)")
    _REGISTERED[name] = check
    return name


def _entry_points() -> dict[str, object]:
    try:
        from importlib.metadata import entry_points

        eps = entry_points(group=ENTRY_POINT_GROUP)
    except Exception:  # noqa: BLE001 - a broken environment: no third-party trials
        return {}
    return {ep.value.strip(): ep for ep in eps}


def registered() -> list[str]:
    """The names a campaign's ``trial`` may take."""
    return sorted({*BUILTIN, *_REGISTERED, *_entry_points()})


def check_trial(name: str, cfg: dict | None = None) -> None:
    """Refuse a trial function that is not registered (or that cannot be loaded); with ``cfg``, run
    its configuration check.  Raises ConfigError naming the problem."""
    from .errors import ConfigError

    if name in BUILTIN:
        from .trial import check_selection_config as check
    elif name in _REGISTERED:
        check = _REGISTERED[name]
    elif name in _entry_points():
        try:
            _entry_points()[name].load()
        except Exception as exc:  # noqa: BLE001
            raise ConfigError(
                f"trial: cannot load {name!r} (entry point of group {ENTRY_POINT_GROUP}): {type(exc).__name__}: {exc}"
            ) from None
        check = None
    else:
        raise ConfigError(
            f"trial: {name!r} is not a registered trial function (a campaign file may only "
            f"name one of: {', '.join(registered())}; register others with "
            f"hullnav.campaign.register_trial or the {ENTRY_POINT_GROUP!r} entry-point group)"
        )
    if cfg is not None and check is not None:
        check(cfg)


def resolve(name: str):
    """The trial function of an accepted name (imported by name: also in worker processes)."""
    from .trial import import_by_name

    return import_by_name(name)
