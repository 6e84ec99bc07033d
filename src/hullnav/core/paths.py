"""Where the C++ package was installed with the Python one (``python -m hullnav --cmake-dir``)."""

from __future__ import annotations

from pathlib import Path


def _install_dir() -> Path:
    # The compiled extension sits in the installed package folder, beside include/ and cmake/
    # (also for an editable install, whose Python sources live elsewhere).
    from .. import _core

    return Path(_core.__file__).resolve().parent


def cmake_dir() -> str:
    """The folder holding hullnavConfig.cmake: ``find_package(hullnav CONFIG)`` with ``hullnav_DIR`` set to it,
    or this folder's parent on ``CMAKE_PREFIX_PATH``."""
    d = _install_dir() / "cmake"
    if not (d / "hullnavConfig.cmake").is_file():
        raise FileNotFoundError(f"hullnavConfig.cmake is not installed under {d}")
    return str(d)


def include_dir() -> str:
    """The folder holding ``hullnav/core.hpp`` (the header-only C++ core)."""
    d = _install_dir() / "include"
    if not (d / "hullnav" / "core.hpp").is_file():
        raise FileNotFoundError(f"the C++ headers are not installed under {d}")
    return str(d)
