cmake_minimum_required(VERSION 3.25)
project(comanip VERSION 0.1.0 LANGUAGES CXX)

option(COMANIP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(COMANIP_WERROR "Treat warnings as errors" OFF)
option(COMANIP_MPI "Build comanip roa with MPI (OpenMPI) to shard sweeps across processes" OFF)
option(COMANIP_BUILD_BENCH "Build the Google Benchmark programs under bench/" OFF)
option(COMANIP_PYTHON "Build the Python module comanip (pybind11; python/)" ON)
option(COMANIP_FUZZ "Build the libFuzzer targets under fuzz/ (clang; on in the asan preset)" OFF)

# A plain `cmake -S . -B DIR` builds what the presets build (Release). With no
# build type (GCC at -O0) LaneTrig.SinCosAgreeWithLibm fails: the AVX2 lanes'
# cos is 3.8e-13 off libm at x = 61335, against its bound 2.3e-16.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Debug, Release, RelWithDebInfo or MinSizeRel" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
include(GNUInstallDirs)

# Every dependency comes from a Debian 12 package; a missing one stops the
# configure step with the package to install (scripts/install-deps.sh).
macro(comanip_require name package)
  find_package(${name} CONFIG QUIET ${ARGN})
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "comanip needs ${name}: install the Debian package '${package}' "
                        "(or run scripts/install-deps.sh)")
  endif()
endmacro()

comanip_require(Eigen3 libeigen3-dev)
comanip_require(SUNDIALS libsundials-dev)
comanip_require(NLopt libnlopt-cxx-dev)
comanip_require(Boost libboost-dev)
comanip_require(CLI11 libcli11-dev)
comanip_require(tomlplusplus libtomlplusplus-dev)
comanip_require(fmt libfmt-dev)
find_package(OpenMP)
if(NOT OpenMP_CXX_FOUND)
  message(FATAL_ERROR "comanip needs OpenMP: install the Debian package 'libgomp1' (part of g++)")
endif()
# Rigorous interval arithmetic for the certified-set prover (src/comanip/verify/):
# MPFI (no CMake or pkg-config file in Debian 12) over MPFR and GMP.
find_path(MPFI_INCLUDE_DIR mpfi.h)
find_library(MPFI_LIBRARY mpfi)
if(NOT MPFI_INCLUDE_DIR OR NOT MPFI_LIBRARY)
  message(FATAL_ERROR "comanip needs MPFI: install the Debian package 'libmpfi-dev' (or run scripts/install-deps.sh)")
endif()
# Plain library paths (not pkg-config's imported target) so that the exported
# package (cmake/install.cmake) carries them to a user's link line too.
find_library(MPFR_LIBRARY mpfr REQUIRED)
find_library(GMP_LIBRARY gmp REQUIRED)
add_library(comanip_mpfi INTERFACE)
target_include_directories(comanip_mpfi INTERFACE ${MPFI_INCLUDE_DIR})
target_link_libraries(comanip_mpfi INTERFACE ${MPFI_LIBRARY} ${MPFR_LIBRARY} ${GMP_LIBRARY})
if(COMANIP_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "COMANIP_MPI needs MPI: install the Debian packages 'libopenmpi-dev' and 'openmpi-bin'")
  endif()
endif()
if(SUNDIALS_VERSION VERSION_LESS 6.4 OR NOT SUNDIALS_VERSION VERSION_LESS 7)
  message(FATAL_ERROR "comanip needs SUNDIALS 6.4 (Debian 12 libsundials-dev), found ${SUNDIALS_VERSION}")
endif()

add_library(comanip_warnings INTERFACE)
target_compile_options(comanip_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${COMANIP_WERROR}>:-Werror>)

# The SIMD lanes' per-ISA files (src/, tests/): AVX2 + FMA, and AVX-512. GCC 12 warns of an
# uninitialized operand inside its own AVX-512 intrinsics when libstdc++'s simd inlines them
# (GCC bug 105593, a false positive fixed in GCC 13): silenced in the AVX-512 files only.
set(COMANIP_AVX2_FLAGS -mavx2 -mfma)
# SLEEF (libsleef-dev): the lanes' vector pow, sin and cos (integrate/lane_simd.hpp).
find_path(SLEEF_INCLUDE_DIR sleef.h)
find_library(SLEEF_LIBRARY sleef)
if(NOT SLEEF_INCLUDE_DIR OR NOT SLEEF_LIBRARY)
  message(FATAL_ERROR "comanip needs SLEEF: install the Debian package 'libsleef-dev' (or run scripts/install-deps.sh)")
endif()
set(COMANIP_AVX512_FLAGS -mavx2 -mfma -mavx512f -mavx512dq -mavx512vl
    $<$<CXX_COMPILER_ID:GNU>:-Wno-uninitialized> $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

# Revision stamped into every CSV's metadata: generated/comanip/revision.cpp, written
# at configure time and brought up to date by every build (cmake/revision.cmake).
configure_file(src/comanip/version.hpp.in ${CMAKE_BINARY_DIR}/generated/comanip/version.hpp @ONLY)
set(COMANIP_REVISION_CPP ${CMAKE_BINARY_DIR}/generated/comanip/revision.cpp)
set(_comanip_revision ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${COMANIP_REVISION_CPP}
    -P ${CMAKE_SOURCE_DIR}/cmake/revision.cmake)
execute_process(COMMAND ${_comanip_revision})
add_custom_target(comanip_revision COMMAND ${_comanip_revision} BYPRODUCTS ${COMANIP_REVISION_CPP} VERBATIM)

add_subdirectory(src)
add_subdirectory(analysis)
if(COMANIP_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/install.cmake)  # cmake --install: program, studies, library, headers, CMake package
if(COMANIP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(COMANIP_FUZZ)
  add_subdirectory(fuzz)
endif()
if(COMANIP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
