// hullnav — umbrella header for the on-board core: everything a flight program needs.
//
//   #include "hullnav/core.hpp"
//   hullnav::select(input, settings, workspace, output);   // the selection engine (engine.hpp)
//
// Header-only C++17; Eigen (fixed-size types) and the standard library only; no heap allocation and
// no exceptions on the computation path.
#pragma once

#include "camera.hpp"
#include "dop.hpp"
#include "engine.hpp"
#include "estimate.hpp"
#include "hull.hpp"
#include "model.hpp"
#include "rotation.hpp"
#include "select.hpp"
#include "status.hpp"
