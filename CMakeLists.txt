cmake_minimum_required(VERSION 3.18...3.31)
project(hullnav VERSION 0.1.0 LANGUAGES CXX)

# Two products:
#   hullnav::core  the header-only C++17 core (Eigen + the standard library): an INTERFACE target,
#                  installed with a hullnavConfig.cmake so that a flight project does
#                  find_package(hullnav CONFIG REQUIRED) + target_link_libraries(app PRIVATE hullnav::core);
#   _core          the Python extension (nanobind), built only when HULLNAV_PYTHON is ON (the default
#                  under pip / scikit-build-core; a plain CMake build of the C++ package needs no Python).
if(DEFINED SKBUILD)
  set(_hullnav_py_default ON)
else()
  set(_hullnav_py_default OFF)
endif()
option(HULLNAV_PYTHON "Build the Python extension hullnav._core" ${_hullnav_py_default})

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- Eigen ---------------------------------------------------------------------------------------
# From the system, or from PyPI: cmeel-eigen installs Eigen3Config.cmake under
# <site-packages>/cmeel.prefix, which CMake does not search by itself.  Ask a Python where that is.
if(HULLNAV_PYTHON)
  find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
  set(_hullnav_python "${Python_EXECUTABLE}")
else()
  find_program(_hullnav_python NAMES python3 python)
endif()
if(_hullnav_python)
  execute_process(
    COMMAND "${_hullnav_python}" -c
            "import sys, os; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
    OUTPUT_VARIABLE HULLNAV_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  list(APPEND CMAKE_PREFIX_PATH ${HULLNAV_CMEEL_PREFIX})
endif()
find_package(Eigen3 3.3 CONFIG REQUIRED)

# ---- hullnav::core (header-only) -----------------------------------------------------------------
add_library(hullnav_core INTERFACE)
add_library(hullnav::core ALIAS hullnav_core)
set_target_properties(hullnav_core PROPERTIES EXPORT_NAME core)
target_compile_features(hullnav_core INTERFACE cxx_std_17)
target_include_directories(hullnav_core INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>)
target_link_libraries(hullnav_core INTERFACE Eigen3::Eigen)
find_package(Threads)
if(Threads_FOUND)
  target_link_libraries(hullnav_core INTERFACE Threads::Threads)  # brute force with threads > 1
endif()

# Where the package lands: the normal prefix layout for a C++ install; inside the wheel's hullnav/
# folder for pip (python -m hullnav --cmake-dir prints it).
if(HULLNAV_PYTHON)
  set(HULLNAV_INSTALL_INCLUDEDIR hullnav/include)
  set(HULLNAV_INSTALL_CMAKEDIR hullnav/cmake)
else()
  set(HULLNAV_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR})
  set(HULLNAV_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/hullnav)
endif()
target_include_directories(hullnav_core INTERFACE $<INSTALL_INTERFACE:${HULLNAV_INSTALL_INCLUDEDIR}>)

install(TARGETS hullnav_core EXPORT hullnavTargets)
install(DIRECTORY cpp/include/hullnav DESTINATION ${HULLNAV_INSTALL_INCLUDEDIR})
install(EXPORT hullnavTargets NAMESPACE hullnav:: DESTINATION ${HULLNAV_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/hullnavConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/hullnavConfig.cmake"
  INSTALL_DESTINATION ${HULLNAV_INSTALL_CMAKEDIR})
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/hullnavConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/hullnavConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/hullnavConfigVersion.cmake"
  DESTINATION ${HULLNAV_INSTALL_CMAKEDIR})

# ---- the Python extension ------------------------------------------------------------------------
if(HULLNAV_PYTHON)
  # nanobind: from the build environment (scikit-build-core), else ask its Python module.
  find_package(nanobind CONFIG QUIET)
  if(NOT nanobind_FOUND)
    execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                    OUTPUT_VARIABLE _nb_dir OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND CMAKE_PREFIX_PATH "${_nb_dir}")
    find_package(nanobind CONFIG REQUIRED)
  endif()

  # NumPy's C API (bind_hull.cpp creates its small result arrays directly).
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
    OUTPUT_VARIABLE HULLNAV_NUMPY_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE)

  file(GLOB HULLNAV_BINDINGS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/bindings/*.cpp")
  # NOMINSIZE: nanobind would otherwise build with -Os; the core's numeric loops want -O3.
  nanobind_add_module(_core NB_STATIC NOMINSIZE ${HULLNAV_BINDINGS})
  target_include_directories(_core SYSTEM PRIVATE "${HULLNAV_NUMPY_INCLUDE}")
  target_link_libraries(_core PRIVATE hullnav::core)
  target_compile_options(_core PRIVATE -O3)
  install(TARGETS _core LIBRARY DESTINATION hullnav)

  # Type stubs for editors (nanobind's stub generator), installed beside the extension.
  if(COMMAND nanobind_add_stub)
    nanobind_add_stub(_core_stub MODULE _core OUTPUT _core.pyi
                      PYTHON_PATH $<TARGET_FILE_DIR:_core> DEPENDS _core MARKER_FILE py.typed)
    install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_core.pyi" "${CMAKE_CURRENT_BINARY_DIR}/py.typed" DESTINATION hullnav)
  endif()
endif()
