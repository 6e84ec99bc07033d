// hullnav — umbrella header for the on-board core.
#pragma once

#include "camera.hpp"
#include "dop.hpp"
#include "model.hpp"
#include "rotation.hpp"
#include "status.hpp"
