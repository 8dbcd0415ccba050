find_package(GTest CONFIG QUIET)
if(NOT GTest_FOUND)
  message(FATAL_ERROR "comanip's tests need GoogleTest: install the Debian package 'libgtest-dev'")
endif()
include(GoogleTest)

# One executable per source directory keeps the link count (and build time on
# two cores) low; tests/ mirrors src/.
function(comanip_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE comanip::comanip GTest::gtest_main comanip_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE COMANIP_BINARY="$<TARGET_FILE:comanip_cli>"
                                             COMANIP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(COMANIP_MPI)
    target_compile_definitions(${name} PRIVATE COMANIP_TEST_MPI COMANIP_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
  # Headers every test file pays for, parsed once per executable instead of once per file
  # (docs/performance.md, "Build time"): GoogleTest, Eigen, fmt and the integrators
  # (CVODE, Dormand-Prince, DOP853) behind integrate.hpp.
  target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <Eigen/Dense> <fmt/format.h>
                            "${PROJECT_SOURCE_DIR}/src/comanip/integrate/integrate.hpp")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir model integrate io cli analysis verify)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(sources)
    comanip_test(${dir}_tests ${sources})
    add_dependencies(${dir}_tests comanip_cli)
  endif()
endforeach()

# The Python module's tests (pytest, tests/python/), one ctest per file. Under
# AddressSanitizer (the asan preset) the module needs the ASan runtime loaded
# first into the uninstrumented interpreter: LD_PRELOAD of clang's shared
# runtime (which carries UBSan's handlers too), leak checking off (CPython's
# own allocations at exit are not ours); the CLI the tests start is linked
# with the static runtime and gets no LD_PRELOAD (tests/python/conftest.py).
if(COMANIP_PYTHON)
  set(python_test_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "PYTHONDONTWRITEBYTECODE=1"
                      "COMANIP_BINARY=$<TARGET_FILE:comanip_cli>")
  set(python_tests ON)
  if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=[^ ]*address")
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-x86_64.so
                    OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(EXISTS "${asan_runtime}")
      list(APPEND python_test_env "LD_PRELOAD=${asan_runtime}" "COMANIP_PRELOAD=${asan_runtime}"
                                  "ASAN_OPTIONS=detect_leaks=0")
    else()
      message(STATUS "Python tests skipped: no shared ASan runtime (libclang_rt.asan-x86_64.so) to preload")
      set(python_tests OFF)
    endif()
  endif()
  if(python_tests)
    foreach(name simulate errors roa tune_forcemap interrupt reproduce)
      add_test(NAME Python.${name}
               COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                       ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${name}.py)
      set_tests_properties(Python.${name} PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 600)
    endforeach()
  endif()
endif()

# Install to a temporary prefix, build a user's project against it, run the
# installed program from elsewhere (tests/install/check.sh; no second library build).
set(installed_python_dir "")
if(COMANIP_PYTHON AND python_tests)
  set(installed_python_dir ${COMANIP_PYTHON_INSTALL_DIR})
endif()
add_test(NAME Install.PrefixExampleAndReproduce
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                 ${CMAKE_CXX_COMPILER} "${CMAKE_CXX_FLAGS}" "${CMAKE_CXX_COMPILER_LAUNCHER}"
                 "${installed_python_dir}" "${Python3_EXECUTABLE}")
set_tests_properties(Install.PrefixExampleAndReproduce PROPERTIES TIMEOUT 600 ENVIRONMENT "COMANIP_PRELOAD=${asan_runtime}")
# The verify tests use the interval type itself (MPFI, a private dependency of the library).
if(TARGET verify_tests)
  target_link_libraries(verify_tests PRIVATE comanip_mpfi)
endif()
# The test problems as lanes models (integrate/lane_problems.hpp) and the lanes'
# interval type (integrate/lane_interval_check.hpp), one object per ISA (stubs
# where the CPU family has no AVX2: the lanes are then unavailable).
add_library(lane_problems OBJECT integrate/lane_problems_avx2.cpp integrate/lane_problems_avx512.cpp
                                 integrate/lane_interval_avx2.cpp integrate/lane_interval_avx512.cpp)
target_link_libraries(lane_problems PRIVATE comanip::comanip comanip_warnings)
target_include_directories(lane_problems PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(integrate_tests PRIVATE lane_problems)
# Boost.Odeint: the second Dormand-Prince 5(4) that integrate/dopri5_test.cpp holds rk.hpp's against.
target_link_libraries(integrate_tests PRIVATE Boost::headers)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(integrate/lane_problems_avx2.cpp integrate/lane_interval_avx2.cpp PROPERTIES
                              COMPILE_OPTIONS "${COMANIP_AVX2_FLAGS}")
  set_source_files_properties(integrate/lane_problems_avx512.cpp integrate/lane_interval_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "${COMANIP_AVX512_FLAGS}")
  target_include_directories(lane_problems PRIVATE ${SLEEF_INCLUDE_DIR})
  target_link_libraries(integrate_tests PRIVATE ${SLEEF_LIBRARY})
endif()
# The per-ISA lanes share no function with plain x86-64 code (integrate/batch.hpp).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME Lanes.IsaObjectsShareNoFunction
           COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-lane-symbols.sh "$<TARGET_OBJECTS:comanip>"
                   "$<TARGET_OBJECTS:lane_problems>")
endif()
