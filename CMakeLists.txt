cmake_minimum_required(VERSION 3.18)
project(granpack LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# Eigen comes from the cmeel-eigen wheel in the build environment; find_package does not look
# inside site-packages/cmeel.prefix by itself, so ask the build's own Python where it is.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import sys, pathlib; print('\\n'.join(p.as_posix() for p in (pathlib.Path(s, 'cmeel.prefix') for s in sys.path) if p.is_dir()))"
  OUTPUT_VARIABLE _cmeel_prefixes OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REPLACE "\n" ";" _cmeel_prefixes "${_cmeel_prefixes}")
list(PREPEND CMAKE_PREFIX_PATH ${_cmeel_prefixes})
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# METIS (nested dissection for the frame's ordering='metis') comes from the cmeel-metis wheel,
# found in the same cmeel prefixes. That wheel ships shared libraries and no CMake package, and
# it lives in the (temporary) build environment only, so the libraries are copied next to _core
# and found there at run time ($ORIGIN). Without it the build goes on and 'metis' is refused.
find_path(METIS_INCLUDE_DIR metis.h)
find_library(METIS_LIBRARY metis)
find_library(GKLIB_LIBRARY GKlib)
if(METIS_INCLUDE_DIR AND METIS_LIBRARY AND GKLIB_LIBRARY)
  message(STATUS "METIS: ${METIS_LIBRARY} (GKlib: ${GKLIB_LIBRARY})")
  set(GRANPACK_METIS ON)
else()
  message(WARNING "METIS not found (cmeel-metis): frame ordering 'metis' will be unavailable")
  set(GRANPACK_METIS OFF)
endif()

# The pure C++ core: no pybind11 here, usable from a C++ program.
add_library(granpack_core STATIC
  cpp/src/grid.cpp
  cpp/src/ordering.cpp
  cpp/src/deposition.cpp
  cpp/src/contacts.cpp
  cpp/src/measure.cpp
  cpp/src/settle.cpp
  cpp/src/dynamics.cpp
  cpp/src/certify.cpp
  cpp/src/feasibility.cpp
  cpp/src/local_check.cpp
  cpp/src/frame.cpp)
target_include_directories(granpack_core PUBLIC cpp/include)
target_link_libraries(granpack_core PUBLIC Eigen3::Eigen)
if(GRANPACK_METIS)
  target_compile_definitions(granpack_core PRIVATE GRANPACK_HAVE_METIS)
  target_include_directories(granpack_core PRIVATE ${METIS_INCLUDE_DIR})
  # GKlib linked directly too: libmetis's own RUNPATH is broken ('$$ORIGIN'), so _core must
  # load GKlib first for libmetis to find it by its soname.
  target_link_libraries(granpack_core PUBLIC ${METIS_LIBRARY} "-Wl,--no-as-needed" ${GKLIB_LIBRARY} "-Wl,--as-needed")
endif()
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # No -ffast-math: the engine relies on IEEE rounding to agree with the Python oracle.
  target_compile_options(granpack_core PRIVATE -O3 -Wall -Wextra)
endif()

pybind11_add_module(_core MODULE
  cpp/bindings/module.cpp
  cpp/bindings/bind_deposition.cpp
  cpp/bindings/bind_contacts.cpp
  cpp/bindings/bind_frame.cpp
  cpp/bindings/bind_settle.cpp
  cpp/bindings/bind_dynamics.cpp
  cpp/bindings/bind_certify.cpp
  cpp/bindings/bind_measure.cpp)
target_link_libraries(_core PRIVATE granpack_core)
install(TARGETS _core DESTINATION granpack)
if(GRANPACK_METIS)
  set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN" BUILD_WITH_INSTALL_RPATH ON)
  foreach(_lib ${METIS_LIBRARY} ${GKLIB_LIBRARY})
    get_filename_component(_real "${_lib}" REALPATH)
    get_filename_component(_name "${_lib}" NAME)
    install(FILES "${_real}" DESTINATION granpack RENAME "${_name}")
  endforeach()
endif()
