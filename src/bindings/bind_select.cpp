// Bindings for the DOP-aware selection algorithms (cpp/include/hullnav/select*.hpp).
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "hullnav/select.hpp"

namespace hullnav::py {

namespace {

struct CoreSelection {
  std::vector<std::int64_t> idx;
  double phi = 0, phi_lower = -INFINITY;
  std::int64_t nodes = 0, evaluated = 0;
  int status = 0;
  int start = 0;
  bool proven = false;
};

enum class Algo { brute, exchange, greedy, optimal, relaxation };

Algo algo_from(const std::string& s) {
  if (s == "brute-force") return Algo::brute;
  if (s == "exchange") return Algo::exchange;
  if (s == "greedy") return Algo::greedy;
  if (s == "optimal") return Algo::optimal;
  if (s == "relaxation") return Algo::relaxation;
  throw InvalidInput("unknown core selection algorithm '" + s + "'");
}

}  // namespace

void register_select(nb::module_& m) {
  nb::class_<CoreSelection>(m, "CoreSelection")
      .def_prop_ro("indices", [](const CoreSelection& c) {
        std::int64_t* d;
        auto a = new_array<std::int64_t>({c.idx.size()}, d);
        std::copy(c.idx.begin(), c.idx.end(), d);
        return a;
      }, nb::rv_policy::move)
      .def_ro("phi", &CoreSelection::phi)
      .def_ro("phi_lower", &CoreSelection::phi_lower)
      .def_ro("nodes", &CoreSelection::nodes)
      .def_ro("evaluated", &CoreSelection::evaluated)
      .def_ro("status", &CoreSelection::status)
      .def_ro("start", &CoreSelection::start)
      .def_ro("proven", &CoreSelection::proven);

  m.def(
      "select_core",
      [](const std::string& method, CArr<double, 3> H, std::optional<CArr<double, 1>> weights, std::int64_t k,
         int criterion, double time_limit, int threads, int direction, std::optional<CArr<std::int64_t, 1>> initial,
         std::int64_t max_nodes, std::int64_t max_iter, double rel_tol, int starts, double gap_tol) {
        const Algo algo = algo_from(method);
        const std::int64_t n = static_cast<std::int64_t>(H.shape(0));
        if (H.shape(1) != 2 || H.shape(2) != 6) throw InvalidInput("H must have shape (n, 2, 6)");
        if (weights && static_cast<std::int64_t>(weights->shape(0)) != n)
          throw InvalidInput("weights: need one per point");
        if (criterion < 0 || criterion > 3) throw InvalidInput("criterion must be 0..3");
        if (k < 1 || k > n) throw InvalidInput("k must be in 1..n (n = " + std::to_string(n) + "), got " + std::to_string(k));
        std::vector<double> U(12 * static_cast<size_t>(n));
        check(make_weighted_rows(H.data(), weights ? weights->data() : nullptr, n, U.data()),
              "Jacobian rows and weights must be finite (weights > 0)");
        SelectProblem P{U.data(), n, static_cast<Criterion>(criterion)};
        SelectOptions o;
        o.time_limit_s = time_limit;
        o.threads = threads;
        o.direction = direction;
        o.max_nodes = max_nodes > 0 ? max_nodes : o.max_nodes;
        o.max_iter = max_iter;
        o.rel_tol = rel_tol;
        o.starts = starts;
        o.gap_tol = gap_tol;
        // time_limit (inf = none, else finite > 0) and gap_tol (finite >= 0) are checked by the core
        std::vector<std::int64_t> init;
        if (initial) {
          init.assign(initial->data(), initial->data() + initial->shape(0));
          for (std::int64_t i : init)
            if (i < 0 || i >= n) throw InvalidInput("initial subset index out of range");
          o.initial = init.data();
          o.n_initial = static_cast<std::int64_t>(init.size());
        }
        int T = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
        if (T < 1) T = 1;
        if (T > kMaxBruteThreads) T = kMaxBruteThreads;
        o.threads = T;
        if (algo == Algo::brute && binom_sat(n, k) >= (std::int64_t(1) << 62))
          throw InvalidInput("brute-force: C(n, k) is too large to enumerate");
        std::vector<double> wd(optimal_workspace_doubles(n, k) + relax_workspace_doubles(n) +
                               greedy_workspace_doubles(n) + 64);
        std::vector<std::int64_t> wi(optimal_workspace_ints(n, k) + brute_force_workspace_ints(k, T) +
                                     greedy_workspace_ints(n) + 64);
        Arena A{wd.data(), wd.size(), 0, wi.data(), wi.size(), 0};
        CoreSelection out;
        out.idx.assign(static_cast<size_t>(k), -1);
        SelectResult R;
        R.idx = out.idx.data();
        Status s;
        {
          nb::gil_scoped_release release;
          switch (algo) {
            case Algo::brute: s = select_brute_force(P, k, o, A, R); break;
            case Algo::exchange: s = select_exchange(P, k, o, A, R); break;
            case Algo::greedy: s = select_greedy(P, k, o, A, R); break;
            case Algo::optimal: s = select_optimal(P, k, o, A, R); break;
            default: s = select_relaxation(P, k, o, A, R); break;
          }
        }
        if (s != Status::ok && s != Status::time_limit) raise(s, method);
        out.phi = R.phi;
        out.phi_lower = R.phi_lower;
        out.nodes = R.nodes;
        out.evaluated = R.evaluated;
        out.status = static_cast<int>(s);
        out.start = R.start;
        out.proven = R.proven;
        return out;
      },
      nb::arg("method"), nb::arg("H"), nb::arg("weights") = nb::none(), nb::arg("k"), nb::arg("criterion") = 0,
      nb::arg("time_limit") = kNoTimeLimit, nb::arg("threads") = 0, nb::arg("direction") = -1,
      nb::arg("initial") = nb::none(), nb::arg("max_nodes") = 0, nb::arg("max_iter") = 0,
      nb::arg("rel_tol") = 1e-7, nb::arg("starts") = 0, nb::arg("gap_tol") = 1e-4,
      "Run a core selection algorithm on Jacobian rows H (n, 2, 6). Returns CoreSelection "
      "(indices, phi = surrogate value, phi_lower = proven bound on the best phi, nodes, evaluated, status).");

  m.def(
      "max_area_kgon",
      [](CArr<double, 2> xy, std::int64_t k) {
        const std::int64_t h = static_cast<std::int64_t>(xy.shape(0));
        if (xy.shape(1) != 2) throw InvalidInput("xy must have shape (h, 2)");
        if (k < 3 || k > h) throw InvalidInput("max-area: need 3 <= k <= number of hull vertices");
        std::vector<double> best(max_area_workspace_doubles(h, k));
        std::vector<std::int64_t> back(max_area_workspace_ints(h, k));
        std::int64_t* d;
        auto out = new_array<std::int64_t>({static_cast<size_t>(k)}, d);
        double area;
        check(max_area_kgon(xy.data(), h, k, best.data(), back.data(), d, area), "max-area");
        return nb::make_tuple(out, area);
      },
      nb::arg("xy"), nb::arg("k"),
      "Largest-area k-gon among the vertices of a counter-clockwise convex polygon: (indices, area).");

  m.def("revolving_door_unrank", [](std::int64_t n, std::int64_t k, std::int64_t r) {
    if (k < 0 || k > n || r < 0 || r >= binom_sat(n, k)) throw InvalidInput("rank out of range");
    std::int64_t* d;
    auto out = new_array<std::int64_t>({static_cast<size_t>(k)}, d);
    unrank_revolving_door(n, k, r, d);
    return out;
  });
}

}  // namespace hullnav::py
