// Bindings for the selection engine (cpp/include/hullnav/engine.hpp): the settings object itself
// (hullnav.SelectSettings, the C++ hullnav::SelectSettings), one call, hullnav._core.select(camera,
// pose, points, settings, ...), which returns a Selection, and the enums.  The binding converts
// arguments, owns the workspace (per-thread buffers) and turns a refused call into one clear Python
// exception; every decision is the engine's, and every settings check is the C++ check().
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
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

using Settings = nb::class_<SelectSettings>;

// ---- the options: one registration line per SelectSettings field ----------------------------------

constexpr std::uint32_t kAllMethods = (1u << kMethodCount) - 1;
constexpr std::uint32_t bit(Method m) { return 1u << static_cast<int>(m); }

// What the binding knows of an option besides its field: the Python name, check()'s reason for it
// (none: every value of the C++ type is valid), the C++ type in words and the methods that read it.
struct OptionInfo {
  const char* name;
  SelectReason reason;
  const char* type_text;
  std::uint32_t methods;
  const char* doc;
};

std::vector<OptionInfo>& option_table() {
  static std::vector<OptionInfo> table;
  return table;
}

template <class T>
const char* type_text() {
  if constexpr (std::is_same_v<T, bool>) return "True or False";
  else if constexpr (std::is_enum_v<T>) return "one of its names";
  else if constexpr (std::is_same_v<T, std::uint64_t>) return "an integer in 0..2**64 - 1";
  else if constexpr (std::is_integral_v<T>) return "an integer";
  else return "a real number";
}

// One option: a read-write field named as the select() keyword, and its entry in the option table.
template <class T>
void option(Settings& c, const char* name, T SelectSettings::* field, SelectReason why, std::uint32_t methods,
            const char* doc) {
  c.def_rw(name, field, doc);
  option_table().push_back({name, why, type_text<T>(), methods, doc});
}

const OptionInfo* find_option(const char* name) {
  for (const OptionInfo& o : option_table())
    if (std::strcmp(o.name, name) == 0) return &o;
  return nullptr;
}

// The one text that says what an option must be (check()'s reason_message, else its type).
std::string option_message(const OptionInfo& o) {
  if (o.reason != SelectReason::none) return reason_message(o.reason);
  return std::string(o.name) + " must be " + o.type_text;
}

// check(settings) as a Python exception: the reason's text and the offending value.
void check_settings(const SelectSettings& s) {
  SelectReason why = SelectReason::none;
  if (check(s, &why)) return;
  for (const OptionInfo& o : option_table()) {
    if (o.reason != why) continue;
    nb::object self = nb::cast(const_cast<SelectSettings*>(&s), nb::rv_policy::reference);
    throw InvalidInput(option_message(o) + ", got " + nb::repr(self.attr(o.name)).c_str());
  }
  throw InvalidInput(reason_message(why));
}

std::string settings_repr(nb::handle self) {
  static const SelectSettings defaults;
  nb::object d = nb::cast(const_cast<SelectSettings*>(&defaults), nb::rv_policy::reference);
  std::string r = "SelectSettings(";
  bool first = true;
  for (const OptionInfo& o : option_table()) {
    nb::object v = self.attr(o.name);
    if (v.equal(d.attr(o.name))) continue;
    r += (first ? "" : ", ") + std::string(o.name) + "=" + nb::repr(v).c_str();
    first = false;
  }
  return r + ")";
}

bool settings_equal(nb::handle a, nb::handle b) {
  for (const OptionInfo& o : option_table())
    if (!a.attr(o.name).equal(b.attr(o.name))) return false;
  return true;
}

void register_enums(nb::module_& m) {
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
  nb::enum_<Attitude>(m, "Attitude", "Attitude parameterisation of the Jacobian (hullnav::Attitude).")
      .value("euler", Attitude::euler_paper)
      .value("rotvec", Attitude::rotvec_camera);
}

// The option lines.  Adding an option: its field and check line in settings.hpp, one line here, its
// row in docs/selection.md.
void register_options(Settings& c) {
  using R = SelectReason;
  using M = Method;
  const std::uint32_t all = kAllMethods;
  const std::uint32_t limited =
      bit(M::max_area) | bit(M::greedy) | bit(M::exchange) | bit(M::relaxation) | bit(M::optimal) | bit(M::brute_force);
  const std::uint32_t hull_based = bit(M::hull) | bit(M::chan) | bit(M::max_area) | bit(M::exchange) | bit(M::optimal);
  option(c, "method", &SelectSettings::method, R::bad_method, all, "the selection method (Method)");
  option(c, "k", &SelectSettings::k, R::bad_k, all, "subset size; 0: the hull size (select's k=None)");
  option(c, "criterion", &SelectSettings::criterion, R::bad_criterion, all, "the criterion minimised (Criterion)");
  option(c, "attitude", &SelectSettings::attitude, R::bad_attitude, all, "the Jacobian's attitude (Attitude)");
  option(c, "certify", &SelectSettings::certify, R::none, all, "add the relaxation's lower bound and the gap");
  option(c, "clamp_k", &SelectSettings::clamp_k, R::none, all, "a k above the candidates takes them all");
  c.def_prop_rw(
      "time_limit",
      [](const SelectSettings& s) -> std::optional<double> {
        if (s.time_limit_s == kNoTimeLimit) return std::nullopt;
        return s.time_limit_s;
      },
      [](SelectSettings& s, std::optional<double> v) { s.time_limit_s = v ? *v : kNoTimeLimit; },
      "seconds for the whole call (None: no limit; time_limit_s in C++)");
  option_table().push_back({"time_limit", R::bad_time_limit, "a real number or None", limited,
                            "seconds for the whole call (None: no limit)"});
  option(c, "gap_tol", &SelectSettings::gap_tol, R::bad_gap_tol, bit(M::optimal),
         "stop once value <= (1 + gap_tol) x the proven bound (0: exact)");
  option(c, "seed", &SelectSettings::seed, R::none, bit(M::random), "the random baseline's seed");
  option(c, "threads", &SelectSettings::threads, R::bad_threads, bit(M::brute_force), "threads (0: all cores)");
  option(c, "start", &SelectSettings::start, R::bad_start, bit(M::exchange) | bit(M::optimal),
         "start policy (ExchangeStart)");
  option(c, "both_below", &SelectSettings::both_below, R::bad_both_below, bit(M::exchange) | bit(M::optimal),
         "auto start: also greedy backward elimination when n <= both_below");
  option(c, "restarts", &SelectSettings::restarts, R::bad_restarts, bit(M::exchange), "perturbation restarts");
  option(c, "direction", &SelectSettings::direction, R::bad_direction, bit(M::greedy),
         "-1 backward elimination, +1 forward selection");
  option(c, "max_nodes", &SelectSettings::max_nodes, R::bad_max_nodes, bit(M::optimal), "node limit");
  option(c, "max_subsets", &SelectSettings::max_subsets, R::bad_max_subsets, bit(M::brute_force),
         "refuse more subsets without a time limit (inf: no cap)");
  option(c, "rel_tol", &SelectSettings::rel_tol, R::bad_rel_tol, bit(M::relaxation),
         "relative convergence of the relaxation's bound (and certify's)");
  option(c, "max_iter", &SelectSettings::max_iter, R::bad_max_iter, bit(M::relaxation) | bit(M::optimal),
         "relaxation iterations (0: automatic)");
  option(c, "hull_tol_px", &SelectSettings::hull_tol_px, R::bad_hull_tol, hull_based,
         "the hull drops vertices within this distance (px) of their neighbours' line");
}

void register_settings(nb::module_& m) {
  Settings c(m, "SelectSettings",
             "How to select: the C++ hullnav::SelectSettings itself.  hullnav.select builds one from its keywords "
             "(hullnav.select_settings); every field has the C++ default.");
  c.def(nb::init<>())
      .def(nb::init<const SelectSettings&>(), nb::arg("other"), "a copy")
      .def("__copy__", [](const SelectSettings& s) { return SelectSettings(s); })
      .def(
          "__deepcopy__", [](const SelectSettings& s, nb::handle) { return SelectSettings(s); }, nb::arg("memo"))
      .def("check", &check_settings,
           "raise InvalidInputError naming the first invalid field and its value (the C++ check())")
      .def("__repr__", [](nb::handle self) { return settings_repr(self); })
      .def("__eq__",
           [](nb::handle a, nb::handle b) { return nb::isinstance<SelectSettings>(b) && settings_equal(a, b); });
  c.attr("__hash__") = nb::none();
  register_options(c);
  c.def_static(
      "options",
      [] {
        nb::dict d;
        for (const OptionInfo& o : option_table()) {
          nb::list meths;
          for (int i = 0; i < kMethodCount; ++i)
            if (o.methods & (1u << i)) meths.append(method_name(static_cast<Method>(i)));
          d[o.name] = nb::make_tuple(o.doc, nb::tuple(meths));
        }
        return d;
      },
      "{name: (what it does, the methods that read it)} for every option, in field order");
  c.def_static(
      "message",
      [](const char* name) {
        const OptionInfo* o = find_option(name);
        if (!o) throw InvalidInput(std::string("unknown option ") + name);
        return option_message(*o);
      },
      nb::arg("name"), "the one text that says what an option must be");
}

// ---- the result ----------------------------------------------------------------------------------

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
  nb::dict extra;
};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

nb::object to_opt(bool has, double v) { return has ? nb::object(nb::float_(v)) : nb::object(nb::none()); }

nb::object opt_int(std::int64_t v) { return v < 0 ? nb::object(nb::none()) : nb::object(nb::int_(v)); }

const char* status_name(const SelectOutput& o) { return o.status == Status::time_limit ? "time_limit" : "ok"; }

nb::dict selection_dict(const PySelection& s) {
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
  d["nodes"] = opt_int(s.o.nodes);
  d["status"] = status_name(s.o);
  d["proven_optimal"] = s.o.proven_optimal;
  nb::list idx;
  const std::int64_t* p =
      static_cast<const std::int64_t*>(nb::cast<nb::ndarray<const std::int64_t, nb::ndim<1>>>(s.indices).data());
  for (std::int64_t j = 0; j < s.o.k; ++j) idx.append(p[j]);
  d["indices"] = idx;
  for (auto kv : s.extra) d[kv.first] = kv.second;
  return d;
}

void register_selection(nb::module_& m) {
  using S = PySelection;
  nb::class_<S>(m, "Selection", "A selected subset and how good it is (returned by hullnav.select).")
      .def_prop_ro(
          "indices", [](const S& s) { return s.indices; },
          "int64 indices into the input points (counter-clockwise for hull/chan, else ascending)")
      .def_prop_ro("k", [](const S& s) { return s.o.k; })
      .def_prop_ro("method", [](const S& s) { return std::string(method_name(s.method)); })
      .def_prop_ro("criterion", [](const S& s) { return std::string(criterion_name(s.criterion)); })
      .def_prop_ro(
          "pdop", [](const S& s) { return s.o.pdop; }, "PDOP (m/px)")
      .def_prop_ro(
          "adop", [](const S& s) { return s.o.adop; }, "ADOP (rad/px)")
      .def_prop_ro("gdop", [](const S& s) { return s.o.gdop; })
      .def_prop_ro(
          "value", [](const S& s) { return s.o.value; },
          "the criterion's value (PDOP, ADOP, GDOP, or log det G for logdet)")
      .def_prop_ro(
          "seconds", [](const S& s) { return s.o.seconds; },
          "wall time of the method in the core (not of the DOP evaluation)")
      .def_prop_ro("n_points", [](const S& s) { return s.o.n_points; })
      .def_prop_ro(
          "n_visible", [](const S& s) { return s.o.n_candidates; },
          "candidates the method chose from (visible points, or candidates in front of the camera)")
      .def_prop_ro("hull_size", [](const S& s) { return opt_int(s.o.hull_size); })
      .def_prop_ro(
          "lower_bound", [](const S& s) { return to_opt(s.o.has_bound, s.o.lower_bound); },
          "proven lower bound on the best value of any k-subset, or None")
      .def_prop_ro(
          "gap", [](const S& s) { return to_opt(s.o.has_bound, s.o.gap); },
          "value / lower_bound - 1 (log det: value - lower_bound): a proven bound on the excess, or None")
      .def_prop_ro("proven_optimal", [](const S& s) { return s.o.proven_optimal; })
      .def_prop_ro("nodes", [](const S& s) { return opt_int(s.o.nodes); })
      .def_prop_ro(
          "status", [](const S& s) { return std::string(status_name(s.o)); },
          "'ok', or 'time_limit' when a limit stopped the search (the result is still valid)")
      .def_prop_ro(
          "extra", [](const S& s) { return s.extra; }, "method-specific details (a dict)")
      .def("as_dict", &selection_dict, "a JSON-ready dict of the result")
      .def("__repr__", [](const S& s) {
        return std::string("Selection(method='") + method_name(s.method) + "', k=" + std::to_string(s.o.k) + ", " +
               criterion_name(s.criterion) + "=" + num(s.o.value) +
               (s.o.has_bound ? ", gap=" + num(s.o.gap) : std::string()) + ")";
      });
}

// ---- the call ------------------------------------------------------------------------------------

// A refused call as one Python exception (the texts of the input reasons, with the numbers).
[[noreturn]] void refuse(const SelectOutput& o, const SelectSettings& s, bool measured) {
  const std::string what = measured ? "candidates in front of the camera" : "visible points";
  const std::string meth = std::string("method '") + method_name(s.method) + "'";
  const std::string row = std::to_string(o.reason_index);
  switch (o.reason) {
    case SelectReason::k_below_minimum:
      throw InvalidInput("k must be at least " + std::to_string(o.need) + " to fix a pose, got " + std::to_string(s.k));
    case SelectReason::k_above_candidates:
      throw InvalidInput("k = " + std::to_string(s.k) + " exceeds the number of " + what + " (" +
                         std::to_string(o.n_candidates) + ")");
    case SelectReason::points_not_finite: throw InvalidInput(std::string(reason_message(o.reason)) + " at row " + row);
    case SelectReason::image_not_finite: throw InvalidInput(std::string(reason_message(o.reason)) + " at row " + row);
    case SelectReason::bad_sigma:
      throw InvalidInput(std::string(reason_message(o.reason)) + " (bad at row " + row + ")");
    case SelectReason::bad_candidate: throw InvalidInput(std::string(reason_message(o.reason)) + " at position " + row);
    case SelectReason::bad_point_cov:
      throw InvalidInput(std::string(reason_message(o.reason)) + " (bad at row " + row + ")");
    case SelectReason::gimbal_lock: throw Degenerate(std::string(reason_message(o.reason)) + " (attitude='rotvec')");
    case SelectReason::too_few_candidates:
      throw TooFewPoints("need at least " + std::to_string(o.need) + " " + what + ", got " +
                         std::to_string(o.n_candidates) + " of " + std::to_string(o.n_points));
    case SelectReason::too_many_subsets:
      throw InvalidInput("brute-force: C(n, k) exceeds max_subsets = " + num(s.max_subsets) +
                         " subsets; use method='optimal', or pass time_limit or a larger max_subsets");
    case SelectReason::selection_too_small:
      throw TooFewPoints(meth + " selected fewer points than a pose needs (" + std::to_string(o.need) +
                         "); the hull has " + std::to_string(o.hull_size) + " vertices");
    case SelectReason::singular_selection: throw Degenerate(meth + ": " + reason_message(o.reason));
    case SelectReason::method_failed: raise(o.status, meth);
    case SelectReason::no_subset_in_time:
      throw Error(meth + ": the time limit (" + num(s.time_limit_s) +
                  " s) ran out before any k-subset that gives a "
                  "pose was found; pass a longer time_limit, or use method='optimal' (it always has a subset)");
    default:
      if (o.status == Status::invalid_input) throw InvalidInput(reason_message(o.reason));
      raise(o.status, "select");
  }
}

// The problem's arrays as a SelectInput (shapes checked here; values by the engine).
SelectInput make_input(const Camera& cam, const PoseEx& pose, const CArr<double, 2>& pts,
                       const std::optional<CArr<double, 1>>& sigma, const std::optional<CArr<double, 2>>& image_xy,
                       const std::optional<CArr<std::int64_t, 1>>& candidates,
                       const std::optional<CArr<double, 3>>& point_cov) {
  const std::int64_t m = static_cast<std::int64_t>(pts.shape(0));
  if (point_cov &&
      (static_cast<std::int64_t>(point_cov->shape(0)) != m || point_cov->shape(1) != 2 || point_cov->shape(2) != 2))
    throw InvalidInput("point_cov must have shape (" + std::to_string(m) + ", 2, 2)");
  if (pts.shape(1) != 3) throw InvalidInput("points must have shape (m, 3)");
  if (sigma && static_cast<std::int64_t>(sigma->shape(0)) != m)
    throw InvalidInput("sigma_px: expected one value per point, shape (" + std::to_string(m) + ",)");
  if (image_xy && (static_cast<std::int64_t>(image_xy->shape(0)) != m || image_xy->shape(1) != 2))
    throw InvalidInput("image_xy must have shape (" + std::to_string(m) + ", 2)");
  SelectInput in;
  in.camera = cam;
  in.pose = pose.pose;
  if (pose.has_angles) in.euler = pose.angles.data();
  in.points = pts.data();
  in.m = m;
  in.sigma_px = sigma ? sigma->data() : nullptr;
  in.point_cov = point_cov ? point_cov->data() : nullptr;
  in.image_xy = image_xy ? image_xy->data() : nullptr;
  if (candidates) {
    in.candidates = candidates->data();
    in.n_candidates = static_cast<std::int64_t>(candidates->shape(0));
    if (in.n_candidates == 0) {
      static const std::int64_t none = -1;  // an empty list: no candidates at all
      in.candidates = &none;
    }
  }
  return in;
}

// The method-specific details of a result (Selection.extra).
void fill_extra(PySelection& res, const SelectSettings& s, bool dop_aware) {
  const SelectOutput& o = res.o;
  nb::dict& e = res.extra;
  if (dop_aware) {
    e["phi"] = o.phi;
    e["evaluated"] = o.evaluated;
  }
  switch (s.method) {
    case Method::hull:
      e["hull_size"] = o.hull_size;
      if (o.capped) e["capped"] = true;
      break;
    case Method::chan: e["capped"] = o.capped; break;
    case Method::max_area:
      e["hull_size"] = o.hull_size;
      if (o.grown) e["grown"] = true;
      else e["area_px2"] = o.area_px2;
      break;
    case Method::exchange:
      e["start"] = start_name(o.start);
      e["passes"] = o.iterations;
      break;
    case Method::optimal:
      e["proven"] = o.proven_optimal;
      e["partition"] = o.partition == 1 ? "clusters" : (o.partition == 2 ? "regions" : "none");
      break;
    case Method::brute_force:
      e["proven"] = o.proven_optimal;
      e["subsets"] = binom_sat(o.n_candidates, o.k);
      break;
    case Method::relaxation: e["iterations"] = o.iterations; break;
    case Method::greedy: e["direction"] = s.direction > 0 ? "forward" : "backward"; break;
    default: break;
  }
}

// max-area's dynamic programme takes (k + 1) x m doubles and as many integers from the workspace (k = m
// for the hull size): refused above this many entries (512 MiB, issue #13) before anything is allocated.
constexpr std::int64_t kMaxAreaEntries = std::int64_t(1) << 25;

void check_max_area_memory(const SelectSettings& s, std::int64_t m) {
  if (s.method != Method::max_area) return;
  const std::int64_t kk = (s.k <= 0 || s.k > m) ? m : s.k;
  const double entries = (static_cast<double>(kk) + 1) * static_cast<double>(m);
  if (entries <= static_cast<double>(kMaxAreaEntries)) return;
  char gib[32];
  std::snprintf(gib, sizeof gib, "%.1f", entries * 16 / 1073741824.0);
  const std::string ms = std::to_string(m), lim = std::to_string(kMaxAreaEntries);
  throw InvalidInput("method 'max-area' with " + ms + " points and k=" + (s.k == 0 ? "None" : std::to_string(s.k)) +
                     " needs (k + 1) x " + ms + " workspace entries (" + gib + " GiB), more than the limit of " + lim +
                     " (512 MiB); pass a smaller k (k * points <= " + lim + "), or use method='exchange'");
}

bool is_dop_aware(Method m) {
  return m == Method::exchange || m == Method::optimal || m == Method::brute_force || m == Method::relaxation ||
         m == Method::greedy;
}

// Run the engine in per-thread buffers, grown as needed (released after a very large call); not
// zero-filled (the core needs no initialised workspace: a first call at n = 5 000 spent 2 ms clearing
// 4 MB it did not use with a 1 ms limit).  The GIL is released while a DOP-aware method runs.
PySelection run_engine(const SelectInput& in, SelectSettings s, std::chrono::steady_clock::time_point t_entry) {
  const SelectWorkspaceSize need = select_workspace_size(s, in.m);
  static thread_local Scratch<double> wd;
  static thread_local Scratch<std::int64_t> wi;
  static thread_local Scratch<HullPoint> wh;
  static thread_local Scratch<std::int64_t> wout;
  wd.reserve(need.doubles);
  wi.reserve(need.ints);
  wh.reserve(need.hull_points);
  wout.reserve(static_cast<size_t>(in.m) + 1);
  SelectWorkspace ws{wd.data(), wd.size(), wi.data(), wi.size(), wh.data(), wh.size()};
  const double time_limit = s.time_limit_s;
  if (time_limit != kNoTimeLimit) {  // the limit bounds the whole call: the checks and the workspace come off it
    const double spent = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_entry).count();
    s.time_limit_s = std::max(time_limit - spent, 1e-9);
  }
  PySelection res;
  res.o.indices = wout.data();
  Status st;
  if (is_dop_aware(s.method) || s.certify) {
    nb::gil_scoped_release release;
    st = hullnav::select(in, s, ws, res.o);
  } else {
    st = hullnav::select(in, s, ws, res.o);
  }
  s.time_limit_s = time_limit;
  if (!usable(st) || res.o.reason != SelectReason::none) refuse(res.o, s, in.image_xy != nullptr);
  std::int64_t* d;
  auto a = new_array<std::int64_t>({static_cast<size_t>(res.o.k)}, d);
  std::copy(wout.data(), wout.data() + res.o.k, d);
  res.indices = nb::cast(a);
  if (need.doubles > (std::size_t(1) << 22)) {  // do not pin a huge workspace to the thread
    wd.release();
    wi.release();
    wh.release();
    wout.release();
  }
  res.method = s.method;
  res.criterion = s.criterion;
  fill_extra(res, s, is_dop_aware(s.method));
  return res;
}

void register_select_call(nb::module_& m) {
  m.def(
      "select",
      [](const Camera& cam, const PoseEx& pose, CArr<double, 2> pts, const SelectSettings& settings,
         std::optional<CArr<double, 1>> sigma, std::optional<CArr<double, 2>> image_xy,
         std::optional<CArr<std::int64_t, 1>> candidates, std::optional<CArr<double, 3>> point_cov) {
        const auto t_entry = std::chrono::steady_clock::now();  // time_limit counts from here
        check_settings(settings);
        const SelectInput in = make_input(cam, pose, pts, sigma, image_xy, candidates, point_cov);
        check_max_area_memory(settings, in.m);
        return run_engine(in, settings, t_entry);
      },
      nb::arg("camera"), nb::arg("pose"), nb::arg("points"), nb::arg("settings"), nb::arg("sigma").none() = nb::none(),
      nb::arg("image_xy").none() = nb::none(), nb::arg("candidates").none() = nb::none(),
      nb::arg("point_cov").none() = nb::none(),
      "The selection engine (hullnav::select) with these settings: use hullnav.select / hullnav.select_from_image.");
}

void register_polygon_tools(nb::module_& m) {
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
  m.def(
      "deadline_seconds_left", [](double seconds) { return Deadline(seconds).left(); }, nb::arg("seconds"),
      "Seconds left on a fresh core Deadline(seconds) (inf: no deadline; tests that a huge finite limit is finite).");
}

}  // namespace

void register_select(nb::module_& m) {
  register_enums(m);
  register_settings(m);
  register_selection(m);
  register_select_call(m);
  register_polygon_tools(m);
}

}  // namespace hullnav::py
