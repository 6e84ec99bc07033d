"""Method specs: the one parser of ``"method[:criterion][@points]"`` strings.

A spec names a selection method with an optional criterion, e.g. ``"exchange:gdop"``, as the CLI's
``--methods`` lists, the studies' method lists and the campaigns write them.  Where the Basilisk
pose sensor runs it, a suffix says which image points the selection sees: ``"hull@predicted"``
(the inliers' model points projected at the consensus pose) or ``"hull@measured"`` (the measured
image points, the default).  The names are not checked here: :func:`hullnav.select` (or the
caller's own check) does that, with its own messages.
"""

from __future__ import annotations

from typing import NamedTuple

from .errors import InvalidInputError

#: The criterion of a spec without one.
DEFAULT_CRITERION = "pdop"

#: The values of a spec's ``@points`` suffix.
POINTS = ("measured", "predicted")


class MethodSpec(NamedTuple):
    """A parsed spec: ``method``, ``criterion`` (``"pdop"`` when not given) and ``points``
    (``"measured"``, ``"predicted"``, or None when the spec has no ``@`` suffix)."""

    method: str
    criterion: str
    points: str | None


def parse_spec(spec, *, points: bool = False) -> MethodSpec:
    """Parse ``"method[:criterion][@points]"``.

    Parameters
    ----------
    spec : str
        E.g. ``"hull"``, ``"exchange:gdop"``, ``"hull@predicted"``.  An empty criterion
        (``"exchange:"``) is the default one.
    points : bool, optional
        Whether the caller runs the ``@measured`` / ``@predicted`` suffix (the Basilisk pose
        sensor does); elsewhere a suffix is refused rather than ignored.

    Returns
    -------
    MethodSpec
        ``(method, criterion, points)``.

    Raises
    ------
    InvalidInputError
        Not a string, an empty method, a suffix where ``points=False``, or a suffix other than
        ``@measured`` / ``@predicted``.
    """
    if not isinstance(spec, str):
        raise InvalidInputError(f"expected a method string such as 'exchange:gdop', got {spec!r}")
    body, at, on = spec.partition("@")
    method, _, criterion = body.partition(":")
    if not method:
        raise InvalidInputError(f"empty method in {spec!r}")
    if at:
        if not points:
            raise InvalidInputError(
                f"{spec!r}: a @measured / @predicted suffix applies to the Basilisk pose sensor only"
            )
        if on not in POINTS:
            raise InvalidInputError(f"method suffix must be @measured or @predicted, got {spec!r}")
    return MethodSpec(method, criterion or DEFAULT_CRITERION, on if at else None)
