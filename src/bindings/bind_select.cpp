// Bindings for the selection engine (cpp/include/hullnav/engine.hpp): one call, hullnav._core.select,
// returns a Selection.  The binding converts arguments, owns the workspace (per-thread buffers) and
// turns a refused call into one clear Python exception; every decision is the engine's.
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common.hpp"
#include "hullnav/engine.hpp"
#include "model_glue.hpp"

namespace {
// A grow-only buffer that is not value-initialised (std::vector::resize would clear it).
template <class T>
struct Scratch {
  std::unique_ptr<T[]> p;
  std::size_t n = 0;
  void reserve(std::size_t m) {
    if (m > n) {
      p.reset(new T[m]);
      n = m;
    }
  }
  void release() {
    p.reset();
    n = 0;
  }
  T* data() { return p.get(); }
  std::size_t size() const { return n; }
};
}  // namespace

namespace hullnav::py {

namespace {

const char* start_name(int s) {
  switch (s) {
    case 1: return "hull";
    case 2: return "forward";
    case 4: return "backward";
    case 8: return "restart";
    case 16: return "relaxation";
  }
  return "?";
}

// The Python-visible result of a selection (read-only).
struct PySelection {
  nb::object indices;
  SelectOutput o;
  Method method = Method::hull;
  Criterion criterion = Criterion::pdop;
  int direction = -1;
  std::int64_t subsets = 0;
  nb::dict extra;
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

[[noreturn]] void refuse(const SelectOutput& o, const SelectSettings& s, std::int64_t user_k, bool measured,
                         double time_limit) {
  const std::string what = measured ? "candidates in front of the camera" : "visible points";
  const std::string meth = std::string("method '") + method_name(s.method) + "'";
  switch (o.reason) {
    case SelectReason::k_below_minimum:
      throw InvalidInput("k must be at least " + std::to_string(o.need) + " to fix a pose, got " +
                         std::to_string(user_k));
    case SelectReason::k_above_candidates:
      throw InvalidInput("k = " + std::to_string(user_k) + " exceeds the number of " + what + " (" +
                         std::to_string(o.n_candidates) + ")");
    case SelectReason::bad_time_limit:
      throw InvalidInput("time_limit must be a finite number of seconds > 0 (or None for no limit), got " +
                         num(time_limit));
    case SelectReason::bad_gap_tol:
      throw InvalidInput("gap_tol must be a finite number >= 0, got " + num(s.gap_tol));
    case SelectReason::points_not_finite:
      throw InvalidInput("points are not finite (NaN or inf) at row " + std::to_string(o.reason_index));
    case SelectReason::image_not_finite:
      throw InvalidInput("image_xy is not finite (NaN or inf) at row " + std::to_string(o.reason_index));
    case SelectReason::bad_sigma:
      throw InvalidInput("sigma_px must be finite and > 0 for every point (bad at row " +
                         std::to_string(o.reason_index) + ")");
    case SelectReason::bad_candidate:
      throw InvalidInput("candidates: index out of range or repeated at position " + std::to_string(o.reason_index));
    case SelectReason::bad_pose: throw InvalidInput("camera or pose is not valid (finite values, f > 0)");
    case SelectReason::gimbal_lock:
      throw Degenerate("the Euler attitude is at gimbal lock (theta = +-90 deg): its Jacobian is singular; "
                       "use attitude='rotvec'");
    case SelectReason::too_few_candidates:
      throw TooFewPoints("need at least " + std::to_string(o.need) + " " + what + ", got " +
                         std::to_string(o.n_candidates) + " of " + std::to_string(o.n_points));
    case SelectReason::too_many_subsets:
      throw InvalidInput("brute-force: C(n, k) exceeds max_subsets = " + num(s.max_subsets) +
                         " subsets; use method='optimal', or pass time_limit or a larger max_subsets");
    case SelectReason::selection_too_small:
      throw TooFewPoints(meth + " selected fewer points than a pose needs (" + std::to_string(o.need) +
                         "); the hull has " + std::to_string(o.hull_size) + " vertices");
    case SelectReason::singular_selection:
      throw Degenerate(meth + ": the selected points cannot give a pose (H^T H is numerically singular)");
    case SelectReason::method_failed: raise(o.status, meth);
    case SelectReason::no_subset_in_time:
      throw Error(meth + ": the time limit (" + num(time_limit) + " s) ran out before any k-subset that gives a "
                  "pose was found; pass a longer time_limit, or use method='optimal' (it always has a subset)");
    default:
      if (o.status == Status::invalid_input) throw InvalidInput(reason_message(o.reason));
      raise(o.status, "select");
  }
}

nb::object to_opt(bool has, double v) { return has ? nb::object(nb::float_(v)) : nb::object(nb::none()); }

}  // namespace

void register_select(nb::module_& m) {
  nb::enum_<Method>(m, "Method", "Selection methods of the core engine (hullnav::Method).")
      .value("hull", Method::hull)
      .value("chan", Method::chan)
      .value("max_area", Method::max_area)
      .value("greedy", Method::greedy)
      .value("exchange", Method::exchange)
      .value("relaxation", Method::relaxation)
      .value("optimal", Method::optimal)
      .value("brute_force", Method::brute_force)
      .value("random", Method::random)
      .value("all", Method::all);
  nb::enum_<Criterion>(m, "Criterion", "Selection criteria (hullnav::Criterion).")
      .value("pdop", Criterion::pdop)
      .value("adop", Criterion::adop)
      .value("gdop", Criterion::gdop)
      .value("logdet", Criterion::logdet);
  nb::enum_<ExchangeStart>(m, "ExchangeStart", "Exchange/optimal start policy (hullnav::ExchangeStart).")
      .value("auto", ExchangeStart::auto_)
      .value("hull", ExchangeStart::hull)
      .value("forward", ExchangeStart::forward)
      .value("backward", ExchangeStart::backward);

  nb::class_<PySelection>(m, "Selection", "A selected subset and how good it is (returned by hullnav.select).")
      .def_prop_ro("indices", [](const PySelection& s) { return s.indices; },
                   "int64 indices into the input points (counter-clockwise for hull/chan, else ascending)")
      .def_prop_ro("k", [](const PySelection& s) { return s.o.k; })
      .def_prop_ro("method", [](const PySelection& s) { return std::string(method_name(s.method)); })
      .def_prop_ro("criterion", [](const PySelection& s) { return std::string(criterion_name(s.criterion)); })
      .def_prop_ro("pdop", [](const PySelection& s) { return s.o.pdop; }, "PDOP (m/px)")
      .def_prop_ro("adop", [](const PySelection& s) { return s.o.adop; }, "ADOP (rad/px)")
      .def_prop_ro("gdop", [](const PySelection& s) { return s.o.gdop; })
      .def_prop_ro("value", [](const PySelection& s) { return s.o.value; },
                   "the criterion's value (PDOP, ADOP, GDOP, or log det G for logdet)")
      .def_prop_ro("seconds", [](const PySelection& s) { return s.o.seconds; },
                   "wall time of the method in the core (not of the DOP evaluation)")
      .def_prop_ro("n_points", [](const PySelection& s) { return s.o.n_points; })
      .def_prop_ro("n_visible", [](const PySelection& s) { return s.o.n_candidates; },
                   "candidates the method chose from (visible points, or candidates in front of the camera)")
      .def_prop_ro("hull_size", [](const PySelection& s) -> std::optional<std::int64_t> {
        if (s.o.hull_size < 0) return std::nullopt;
        return s.o.hull_size;
      })
      .def_prop_ro("lower_bound", [](const PySelection& s) { return to_opt(s.o.has_bound, s.o.lower_bound); },
                   "proven lower bound on the best value of any k-subset, or None")
      .def_prop_ro("gap", [](const PySelection& s) { return to_opt(s.o.has_bound, s.o.gap); },
                   "value / lower_bound - 1 (log det: value - lower_bound): a proven bound on the excess, or None")
      .def_prop_ro("proven_optimal", [](const PySelection& s) { return s.o.proven_optimal; })
      .def_prop_ro("nodes", [](const PySelection& s) -> std::optional<std::int64_t> {
        if (s.o.nodes < 0) return std::nullopt;
        return s.o.nodes;
      })
      .def_prop_ro("status", [](const PySelection& s) {
        return std::string(s.o.status == Status::time_limit ? "time_limit" : "ok");
      }, "'ok', or 'time_limit' when a limit stopped the search (the result is still valid)")
      .def_prop_ro("extra", [](const PySelection& s) { return s.extra; }, "method-specific details (a dict)")
      .def("as_dict", [](const PySelection& s) {
        nb::dict d;
        d["k"] = s.o.k;
        d["method"] = method_name(s.method);
        d["criterion"] = criterion_name(s.criterion);
        d["pdop"] = s.o.pdop;
        d["adop"] = s.o.adop;
        d["gdop"] = s.o.gdop;
        d["value"] = s.o.value;
        d["seconds"] = s.o.seconds;
        d["n_points"] = s.o.n_points;
        d["n_visible"] = s.o.n_candidates;
        d["lower_bound"] = to_opt(s.o.has_bound, s.o.lower_bound);
        d["gap"] = to_opt(s.o.has_bound, s.o.gap);
        d["nodes"] = s.o.nodes < 0 ? nb::object(nb::none()) : nb::object(nb::int_(s.o.nodes));
        d["status"] = s.o.status == Status::time_limit ? "time_limit" : "ok";
        d["proven_optimal"] = s.o.proven_optimal;
        nb::list idx;
        const std::int64_t* p = static_cast<const std::int64_t*>(
            nb::cast<nb::ndarray<const std::int64_t, nb::ndim<1>>>(s.indices).data());
        for (std::int64_t j = 0; j < s.o.k; ++j) idx.append(p[j]);
        d["indices"] = idx;
        for (auto kv : s.extra) d[kv.first] = kv.second;
        return d;
      }, "a JSON-ready dict of the result")
      .def("__repr__", [](const PySelection& s) {
        return std::string("Selection(method='") + method_name(s.method) + "', k=" + std::to_string(s.o.k) +
               ", " + criterion_name(s.criterion) + "=" + num(s.o.value) +
               (s.o.has_bound ? ", gap=" + num(s.o.gap) : std::string()) + ")";
      });

  m.def(
      "select",
      [](const Camera& cam, const PoseEx& pose, CArr<double, 2> pts, Method method, nb::handle k_, Criterion crit,
         std::optional<CArr<double, 1>> sigma, int attitude, bool certify, double time_limit, double gap_tol,
         std::uint64_t seed, int threads, ExchangeStart start, std::int64_t both_below, int restarts, int direction,
         std::int64_t max_nodes, double max_subsets, double rel_tol, std::int64_t max_iter,
         std::optional<CArr<double, 2>> image_xy, std::optional<CArr<std::int64_t, 1>> candidates, bool clamp_k,
         double hull_tol_px) {
        const auto t_entry = std::chrono::steady_clock::now();  // time_limit counts from here
        const std::int64_t m_ = static_cast<std::int64_t>(pts.shape(0));
        if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
        if (sigma && static_cast<std::int64_t>(sigma->shape(0)) != m_)
          throw InvalidInput("sigma_px: expected one value per point, shape (" + std::to_string(m_) + ",)");
        if (image_xy && (static_cast<std::int64_t>(image_xy->shape(0)) != m_ || image_xy->shape(1) != 2))
          throw InvalidInput("image_xy must have shape (" + std::to_string(m_) + ", 2)");
        if (attitude != 0 && attitude != 1) throw InvalidInput("attitude must be 'euler' or 'rotvec'");
        std::int64_t user_k = 0;
        SelectSettings s;
        if (!k_.is_none()) {
          if (PyBool_Check(k_.ptr()) || !PyIndex_Check(k_.ptr()))
            throw InvalidInput("k must be an integer or None, got " + std::string(nb::repr(k_).c_str()));
          nb::object idx = nb::steal(PyNumber_Index(k_.ptr()));
          if (!idx.is_valid()) throw nb::python_error();
          int overflow = 0;
          long long v = PyLong_AsLongLongAndOverflow(idx.ptr(), &overflow);
          if (overflow > 0) v = (1LL << 62);
          if (overflow < 0) v = -(1LL << 62);
          user_k = v;
          s.k = v;
          if (v <= 0) s.k = 1;  // below the minimum: the engine says so (k = 0 would mean the hull size)
        }
        s.method = method;
        s.criterion = crit;
        s.attitude = attitude == 0 ? Attitude::euler_paper : Attitude::rotvec_camera;
        s.certify = certify;
        s.clamp_k = clamp_k;
        s.time_limit_s = time_limit;
        s.gap_tol = gap_tol;
        s.seed = seed;
        s.threads = threads;
        s.start = start;
        s.both_below = both_below;
        s.restarts = restarts;
        s.direction = direction;
        if (max_nodes > 0) s.max_nodes = max_nodes;  // 0: the default
        s.max_subsets = max_subsets;
        s.rel_tol = rel_tol;
        s.max_iter = max_iter;
        if (!(hull_tol_px >= 0.0) || !std::isfinite(hull_tol_px))
          throw InvalidInput("hull_tol_px must be finite and >= 0, got " + std::to_string(hull_tol_px));
        s.hull_tol_px = hull_tol_px;
        SelectInput in;
        in.camera = cam;
        in.pose = pose.pose;
        if (pose.has_angles) in.euler = pose.angles.data();
        in.points = pts.data();
        in.m = m_;
        in.sigma_px = sigma ? sigma->data() : nullptr;
        in.image_xy = image_xy ? image_xy->data() : nullptr;
        if (candidates) {
          in.candidates = candidates->data();
          in.n_candidates = static_cast<std::int64_t>(candidates->shape(0));
          if (in.n_candidates == 0) {
            static const std::int64_t none = -1;  // an empty list: no candidates at all
            in.candidates = &none;
          }
        }
        // workspace: per-thread buffers, grown as needed (released after a very large call); not
        // zero-filled (the core needs no initialised workspace: a first call at n = 5 000 spent 2 ms
        // clearing 4 MB it did not use with a 1 ms limit)
        const SelectWorkspaceSize need = select_workspace_size(s, m_);
        static thread_local Scratch<double> wd;
        static thread_local Scratch<std::int64_t> wi;
        static thread_local Scratch<HullPoint> wh;
        static thread_local Scratch<std::int64_t> wout;
        wd.reserve(need.doubles);
        wi.reserve(need.ints);
        wh.reserve(need.hull_points);
        wout.reserve(static_cast<size_t>(m_) + 1);
        SelectWorkspace ws{wd.data(), wd.size(), wi.data(), wi.size(), wh.data(), wh.size()};
        // the limit bounds the whole call: what the checks and the workspace took comes off it
        if (std::isfinite(time_limit) && time_limit > 0) {
          const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_entry).count();
          s.time_limit_s = std::max(time_limit - spent, 1e-9);
        }
        std::int64_t* idx = wout.data();
        PySelection res;
        res.o.indices = idx;
        // the DOP-aware methods (they minimise the surrogate phi): the GIL is released while they run
        const bool dop_aware = method == Method::exchange || method == Method::optimal ||
                               method == Method::brute_force || method == Method::relaxation || method == Method::greedy;
        const bool slow = dop_aware || certify;
        Status st;
        if (slow) {
          nb::gil_scoped_release release;
          st = hullnav::select(in, s, ws, res.o);
        } else {
          st = hullnav::select(in, s, ws, res.o);
        }
        if ((st != Status::ok && st != Status::time_limit) || res.o.reason != SelectReason::none) refuse(res.o, s, user_k, in.image_xy != nullptr, time_limit);
        // the result array: the first k entries
        {
          std::int64_t* d;
          auto a = new_array<std::int64_t>({static_cast<size_t>(res.o.k)}, d);
          std::copy(idx, idx + res.o.k, d);
          res.indices = nb::cast(a);
        }
        if (need.doubles > (std::size_t(1) << 22)) {  // do not pin a huge workspace to the thread
          wd.release();
          wi.release();
          wh.release();
          wout.release();
        }
        res.method = method;
        res.criterion = crit;
        res.direction = direction;
        nb::dict& e = res.extra;
        if (dop_aware) {
          e["phi"] = res.o.phi;
          e["evaluated"] = res.o.evaluated;
        }
        switch (method) {
          case Method::hull:
            e["hull_size"] = res.o.hull_size;
            if (res.o.capped) e["capped"] = true;
            break;
          case Method::chan: e["capped"] = res.o.capped; break;
          case Method::max_area:
            e["hull_size"] = res.o.hull_size;
            if (res.o.grown) e["grown"] = true;
            else e["area_px2"] = res.o.area_px2;
            break;
          case Method::exchange:
            e["start"] = start_name(res.o.start);
            e["passes"] = res.o.iterations;
            break;
          case Method::optimal:
            e["proven"] = res.o.proven_optimal;
            e["partition"] = res.o.partition == 1 ? "clusters" : (res.o.partition == 2 ? "regions" : "none");
            break;
          case Method::brute_force:
            e["proven"] = res.o.proven_optimal;
            e["subsets"] = binom_sat(res.o.n_candidates, res.o.k);
            break;
          case Method::relaxation:
            e["iterations"] = res.o.iterations;
            break;
          case Method::greedy:
            e["direction"] = direction > 0 ? "forward" : "backward";
            break;
          default: break;
        }
        return res;
      },
      nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("method"), nb::arg("k").none(),
      nb::arg("criterion"), nb::arg("sigma").none(), nb::arg("attitude"), nb::arg("certify"), nb::arg("time_limit"),
      nb::arg("gap_tol"), nb::arg("seed"), nb::arg("threads"), nb::arg("start"), nb::arg("both_below"),
      nb::arg("restarts"), nb::arg("direction"), nb::arg("max_nodes"), nb::arg("max_subsets"), nb::arg("rel_tol"), nb::arg("max_iter"),
      nb::arg("image_xy").none(), nb::arg("candidates").none(), nb::arg("clamp_k"), nb::arg("hull_tol_px") = 0.0,
      "The selection engine (hullnav::select): use hullnav.select / hullnav.select_from_image.");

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
