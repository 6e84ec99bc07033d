cmake_minimum_required(VERSION 3.18...3.31)
project(hullnav LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(nanobind CONFIG REQUIRED)

# Eigen from PyPI: cmeel-eigen installs Eigen3Config.cmake under <site-packages>/cmeel.prefix,
# which CMake does not search by itself.  Ask the build's Python where that is.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import sys, os; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
  OUTPUT_VARIABLE HULLNAV_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE)
list(APPEND CMAKE_PREFIX_PATH ${HULLNAV_CMEEL_PREFIX})
find_package(Eigen3 3.3 CONFIG REQUIRED)

# NumPy's C API (bind_hull.cpp creates its small result arrays directly).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
  OUTPUT_VARIABLE HULLNAV_NUMPY_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE)

file(GLOB HULLNAV_BINDINGS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/bindings/*.cpp")
# NOMINSIZE: nanobind would otherwise build with -Os; the core's numeric loops want -O3.
nanobind_add_module(_core NB_STATIC NOMINSIZE ${HULLNAV_BINDINGS})
target_include_directories(_core PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/cpp/include")
target_include_directories(_core SYSTEM PRIVATE "${HULLNAV_NUMPY_INCLUDE}")
target_link_libraries(_core PRIVATE Eigen3::Eigen)
target_compile_options(_core PRIVATE -O3)
find_package(Threads REQUIRED)
target_link_libraries(_core PRIVATE Threads::Threads)

install(TARGETS _core LIBRARY DESTINATION hullnav)
install(DIRECTORY cpp/include/hullnav DESTINATION hullnav/include)
