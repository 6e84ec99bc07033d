// The private extension module hullnav._core. Each feature registers itself from its own file.
#include "common.hpp"

NB_MODULE(_core, m) {
  using namespace hullnav::py;
  m.doc() = "hullnav C++ core (private; use the hullnav package)";
  static nb::exception<Error> base(m, "HullnavError", PyExc_ValueError);
  static nb::exception<InvalidInput> e1(m, "InvalidInputError", base.ptr());
  static nb::exception<VisibilityErr> e2(m, "VisibilityError", base.ptr());
  static nb::exception<TooFewPoints> e3(m, "TooFewPointsError", base.ptr());
  static nb::exception<Degenerate> e4(m, "DegenerateGeometryError", base.ptr());
  static nb::exception<NotConverged> e5(m, "NotConvergedError", base.ptr());
  register_model(m);
  register_select(m);
  register_estimate(m);
  register_hull(m);
  register_robust(m);
}
