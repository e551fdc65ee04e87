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

# The pure C++ core: no pybind11 here, usable from a C++ program.
add_library(granpack_core STATIC
  cpp/src/grid.cpp
  cpp/src/deposition.cpp
  cpp/src/contacts.cpp
  cpp/src/settle.cpp
  cpp/src/frame.cpp)
target_include_directories(granpack_core PUBLIC cpp/include)
target_link_libraries(granpack_core PUBLIC Eigen3::Eigen)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  # No -ffast-math: the engine relies on IEEE rounding to agree with the Python oracle.
  target_compile_options(granpack_core PRIVATE -O3 -Wall -Wextra)
endif()

pybind11_add_module(_core MODULE
  cpp/bindings/module.cpp
  cpp/bindings/bind_deposition.cpp
  cpp/bindings/bind_contacts.cpp
  cpp/bindings/bind_frame.cpp
  cpp/bindings/bind_settle.cpp)
target_link_libraries(_core PRIVATE granpack_core)
install(TARGETS _core DESTINATION granpack)
