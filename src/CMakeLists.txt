file(GLOB_RECURSE comanip_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/comanip/*.cpp)
# The N-arm model's runs for one N per translation unit (comanip/narm_runs.hpp says why).
foreach(COMANIP_NARM_N 2 3 4 5 6)
  configure_file(comanip/narm_runs.cpp.in ${CMAKE_BINARY_DIR}/generated/comanip/narm_runs_${COMANIP_NARM_N}.cpp @ONLY)
  list(APPEND comanip_sources ${CMAKE_BINARY_DIR}/generated/comanip/narm_runs_${COMANIP_NARM_N}.cpp)
endforeach()
list(APPEND comanip_sources ${COMANIP_REVISION_CPP})
add_library(comanip ${comanip_sources})
add_dependencies(comanip comanip_revision)
add_library(comanip::comanip ALIAS comanip)
target_include_directories(comanip PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
                                          $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Position-independent so that the Python module (python/) can link it into a shared object.
set_target_properties(comanip PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME comanip)
target_compile_options(comanip PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)
target_compile_features(comanip PUBLIC cxx_std_20)
target_link_libraries(comanip
  PUBLIC Eigen3::Eigen fmt::fmt
         SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
         SUNDIALS::sunlinsoldense_shared SUNDIALS::sunnonlinsolfixedpoint_shared
  PRIVATE tomlplusplus::tomlplusplus NLopt::nlopt OpenMP::OpenMP_CXX comanip_mpfi $<BUILD_INTERFACE:comanip_warnings>)
# The SIMD lanes (integrate/batch.hpp, model/reduced_lanes.hpp, model/narm_lanes.hpp): AVX2 + FMA, and AVX-512, in these files
# only, chosen at run time by batch::best_kernel(); their register type is libstdc++'s
# std::experimental::simd (integrate/lane_simd.hpp). COMANIP_AVX2_FLAGS and
# COMANIP_AVX512_FLAGS (top-level CMakeLists.txt) are the tests' lane files' flags too.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(comanip/model/reduced_lanes_avx2.cpp comanip/model/narm_lanes_avx2.cpp
                              PROPERTIES COMPILE_OPTIONS "${COMANIP_AVX2_FLAGS}")
  set_source_files_properties(comanip/model/reduced_lanes_avx512.cpp comanip/model/narm_lanes_avx512.cpp PROPERTIES
                              COMPILE_OPTIONS "${COMANIP_AVX512_FLAGS}")
  target_include_directories(comanip PRIVATE ${SLEEF_INCLUDE_DIR})
  target_link_libraries(comanip PRIVATE ${SLEEF_LIBRARY})
endif()
# Headers most of the library's files parse, parsed once (docs/performance.md, "Build
# time"). Not for the per-ISA lane files: they are compiled with their own -m flags and
# must share no inline function with the plain x86-64 objects (integrate/batch.hpp).
target_precompile_headers(comanip PRIVATE <Eigen/Core> <fmt/format.h>
                          "${CMAKE_CURRENT_SOURCE_DIR}/comanip/integrate/integrate.hpp")
set_source_files_properties(comanip/model/reduced_lanes_avx2.cpp comanip/model/reduced_lanes_avx512.cpp
                            comanip/model/narm_lanes_avx2.cpp comanip/model/narm_lanes_avx512.cpp
                            PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
# The N-arm kernels call Eigen's inline functions on doubles, which clang at -O1 (the asan
# preset) leaves out of line as weak symbols: stubs there (model/narm_lanes_kernel.hpp).
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set_property(SOURCE comanip/model/narm_lanes_avx2.cpp comanip/model/narm_lanes_avx512.cpp APPEND PROPERTY
               COMPILE_DEFINITIONS COMANIP_NARM_LANES_OFF)
endif()
