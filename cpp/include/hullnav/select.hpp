// hullnav — umbrella header for the DOP-aware selection algorithms.  Every algorithm has the same
// signature:
//     Status select_xxx(const SelectProblem&, std::int64_t k, const SelectOptions&, Arena&, SelectResult&)
// (see select_common.hpp); max_area_kgon works on the image-plane hull instead.
#pragma once

#include "select_bnb.hpp"
#include "select_brute.hpp"
#include "select_common.hpp"
#include "select_exchange.hpp"
#include "select_greedy.hpp"
#include "select_maxarea.hpp"
#include "select_relax.hpp"
