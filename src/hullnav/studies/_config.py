"""Helpers shared by the studies' configuration dataclasses."""

from __future__ import annotations

from ..core.errors import InvalidInputError
from ..core.model import Camera
from ..core.select import methods
from ..core.sensor import PAPER_SENSOR
from ..core.spec import parse_spec


class SensorCamera:
    """Mixin for configuration dataclasses with the fields focal_mm, pixel_um, width, height
    (defaults: :data:`hullnav.core.sensor.PAPER_SENSOR`)."""

    def camera(self) -> Camera:
        return Camera.from_sensor(self.focal_mm, self.pixel_um, self.width, self.height)


FOCAL_MM = float(PAPER_SENSOR["focal_mm"])
PIXEL_UM = float(PAPER_SENSOR["pixel_um"])
WIDTH = int(PAPER_SENSOR["width"])
HEIGHT = int(PAPER_SENSOR["height"])


def _method_of(spec) -> str | None:
    """The method a spec names (:func:`hullnav.core.spec.parse_spec`), or None when it does not parse."""
    try:
        return parse_spec(spec).method
    except InvalidInputError:
        return None


def available_methods(requested) -> list[str]:
    """The specs of ``requested`` whose method exists (in order); raises when none does."""
    have = methods()
    out = [m for m in requested if _method_of(m) in have]
    missing = [m for m in requested if _method_of(m) not in have]
    if missing and not out:
        raise InvalidInputError(f"no such selection method(s): {', '.join(missing)}")
    return out
