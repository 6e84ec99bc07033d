"""The campaign layer's error (re-exported by :mod:`.config`, where it has always been imported from)."""

from __future__ import annotations

from ..core.errors import InvalidInputError


class ConfigError(InvalidInputError):
    """An invalid campaign configuration; the message names the offending key."""
