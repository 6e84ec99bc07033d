"""Helpers shared by the studies' configuration dataclasses."""

from __future__ import annotations

from ..core.errors import InvalidInputError
from ..core.model import Camera
from ..core.select import methods
from ..core.sensor import PAPER_SENSOR


class SensorCamera:
    """Mixin for configuration dataclasses with the fields focal_mm, pixel_um, width, height
    (defaults: :data:`hullnav.core.sensor.PAPER_SENSOR`)."""

    def camera(self) -> Camera:
        return Camera.from_sensor(self.focal_mm, self.pixel_um, self.width, self.height)


FOCAL_MM = float(PAPER_SENSOR["focal_mm"])
PIXEL_UM = float(PAPER_SENSOR["pixel_um"])
WIDTH = int(PAPER_SENSOR["width"])
HEIGHT = int(PAPER_SENSOR["height"])


def split_spec(spec: str) -> tuple[str, str]:
    """'method' or 'method:criterion' (e.g. 'exchange:gdop')."""
    name, _, crit = spec.partition(":")
    return name, crit or "pdop"


def available_methods(requested) -> list[str]:
    have = methods()
    out = [m for m in requested if split_spec(m)[0] in have]
    missing = [m for m in requested if split_spec(m)[0] not in have]
    if missing and not out:
        raise InvalidInputError(f"no such selection method(s): {', '.join(missing)}")
    return out
