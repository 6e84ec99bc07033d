"""The C++ package for flight projects: the top-level CMakeLists builds and installs hullnav::core
without Python, an outside project links it with find_package(hullnav CONFIG REQUIRED), and the
config installed with the wheel is where ``python -m hullnav --cmake-dir`` says."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from cpp_build import ROOT, eigen_include

pytestmark = pytest.mark.skipif(
    shutil.which("cmake") is None or shutil.which("c++") is None, reason="needs cmake and a C++ compiler"
)

APP = """
#include <cstdio>
#include "hullnav/core.hpp"
int main() {
  using namespace hullnav;
  double pts[3 * 8];
  for (int i = 0; i < 8; ++i) { pts[3 * i] = 0.1 * (i % 4) - 0.15; pts[3 * i + 1] = 0.12 * (i / 4) - 0.06 + 0.01 * i; pts[3 * i + 2] = 0; }
  SelectInput in;
  in.camera = Camera::paper();
  in.pose.t = Vec3(0.0, 0.0, 3.0);
  in.points = pts;
  in.m = 8;
  SelectSettings s;
  s.method = Method::optimal;
  s.k = 4;
  static StaticSelectWorkspace<select_workspace_size(SelectSettings{}, 8).bytes()> buffer;
  SelectWorkspace ws = buffer.workspace(s, 8);
  if (!ws.d) return 2;
  std::int64_t idx[8];
  SelectOutput out;
  out.indices = idx;
  if (select(in, s, ws, out) != Status::ok) return 1;
  std::printf("%lld %.12g\\n", static_cast<long long>(out.k), out.pdop);
  return 0;
}
"""

CONSUMER = """
cmake_minimum_required(VERSION 3.18)
project(app LANGUAGES CXX)
find_package(hullnav CONFIG REQUIRED)
add_executable(app main.cpp)
target_link_libraries(app PRIVATE hullnav::core)
target_compile_options(app PRIVATE -fno-exceptions -fno-rtti)
"""


def sh(*cmd, cwd=None):
    res = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout[-3000:]}\n{res.stderr[-3000:]}"
    return res.stdout


def consumer(tmp: Path) -> Path:
    src = tmp / "app"
    src.mkdir()
    (src / "CMakeLists.txt").write_text(CONSUMER)
    (src / "main.cpp").write_text(APP)
    return src


def test_outside_project_links_hullnav_core(tmp_path):
    eigen_prefix = eigen_include().parents[1]  # .../include/eigen3 -> the prefix
    prefix = tmp_path / "prefix"
    # 1. the C++ package alone: no Python, no nanobind
    sh(
        "cmake",
        "-S",
        ROOT,
        "-B",
        tmp_path / "core-build",
        "-DHULLNAV_PYTHON=OFF",
        f"-DCMAKE_INSTALL_PREFIX={prefix}",
        f"-DCMAKE_PREFIX_PATH={eigen_prefix}",
    )
    sh("cmake", "--install", tmp_path / "core-build")
    assert (prefix / "include" / "hullnav" / "core.hpp").is_file()
    # 2. an outside project finds it and links hullnav::core
    src = consumer(tmp_path)
    sh("cmake", "-S", src, "-B", tmp_path / "app-build", f"-DCMAKE_PREFIX_PATH={prefix};{eigen_prefix}")
    sh("cmake", "--build", tmp_path / "app-build")
    exe = next(p for p in (tmp_path / "app-build").rglob("app") if p.is_file())
    k, pdop = sh(exe).split()
    assert int(k) == 4 and float(pdop) > 0


def test_cmake_dir_of_the_installed_wheel(tmp_path):
    d = subprocess.run([sys.executable, "-m", "hullnav", "--cmake-dir"], capture_output=True, text=True, check=True)
    cdir = Path(d.stdout.strip())
    assert (cdir / "hullnavConfig.cmake").is_file() and (cdir / "hullnavTargets.cmake").is_file()
    inc = subprocess.run(
        [sys.executable, "-m", "hullnav", "--include-dir"], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert (Path(inc) / "hullnav" / "engine.hpp").is_file()
    # configuring an outside project against it succeeds (building it is the test above)
    src = consumer(tmp_path)
    sh(
        "cmake",
        "-S",
        src,
        "-B",
        tmp_path / "b",
        f"-Dhullnav_DIR={cdir}",
        f"-DCMAKE_PREFIX_PATH={eigen_include().parents[1]}",
    )
