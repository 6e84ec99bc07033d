// Binding utilities shared by every binding file: the exception hierarchy (the only place where
// a core Status becomes a Python exception), array aliases and array-returning helpers.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <stdexcept>
#include <string>

#include "hullnav/status.hpp"

namespace nb = nanobind;

namespace hullnav::py {

// C++ exception types; each is registered as a Python exception derived from HullnavError,
// which derives from ValueError.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct InvalidInput : Error {
  using Error::Error;
};
struct VisibilityErr : Error {
  using Error::Error;
};
struct TooFewPoints : Error {
  using Error::Error;
};
struct Degenerate : Error {
  using Error::Error;
};
struct NotConverged : Error {
  using Error::Error;
};

[[noreturn]] inline void raise(Status s, const std::string& what) {
  const std::string msg = what.empty() ? std::string(status_message(s)) : what + ": " + status_message(s);
  switch (s) {
    case Status::invalid_input: throw InvalidInput(msg);
    case Status::behind_camera: throw VisibilityErr(msg);
    case Status::too_few_points: throw TooFewPoints(msg);
    case Status::singular:
    case Status::gimbal_lock: throw Degenerate(msg);
    case Status::not_converged: throw NotConverged(msg);
    default: throw Error(msg);
  }
}

inline void check(Status s, const std::string& what = "") {
  if (s != Status::ok) raise(s, what);
}

template <class T, int N>
using CArr = nb::ndarray<const T, nb::ndim<N>, nb::c_contig, nb::device::cpu>;

using NpF64 = nb::ndarray<nb::numpy, double>;
using NpI64 = nb::ndarray<nb::numpy, std::int64_t>;
using NpU8 = nb::ndarray<nb::numpy, std::uint8_t>;
using NpBool = nb::ndarray<nb::numpy, bool>;

// A new C-contiguous NumPy array owning `n` elements of T; `data` receives the pointer.
template <class T>
nb::ndarray<nb::numpy, T> new_array(std::initializer_list<size_t> shape, T*& data) {
  size_t n = 1;
  for (size_t s : shape) n *= s;
  data = new T[n > 0 ? n : 1];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<T*>(p); });
  return nb::ndarray<nb::numpy, T>(data, shape, owner);
}

// Registration hooks, one per binding file (each defined in its own .cpp).
void register_model(nb::module_& m);
void register_select(nb::module_& m);
void register_estimate(nb::module_& m);
void register_hull(nb::module_& m);
void register_robust(nb::module_& m);

}  // namespace hullnav::py
