# Google Benchmark programs (Debian libbenchmark-dev); built with -DCOMANIP_BUILD_BENCH=ON.
comanip_require(benchmark libbenchmark-dev)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE comanip::comanip benchmark::benchmark comanip_warnings)
endforeach()
# The lanes' elementary functions against xsimd, Highway, SLEEF and std::experimental::simd
# (issue 13, item 3): the libraries only this benchmark uses, on AVX-512 only.
comanip_require(xsimd libxsimd-dev)
comanip_require(hwy libhwy-dev)
target_compile_options(simd_library_bench PRIVATE ${COMANIP_AVX512_FLAGS} -mavx512bw -mbmi -mbmi2 -mf16c -mpclmul -maes -mlzcnt
                       -mpopcnt -msse4.2)
target_include_directories(simd_library_bench PRIVATE ${SLEEF_INCLUDE_DIR})
# xsimd is headers only; its Debian CMake target also links "xtl" (libxtl-dev), which it does not need here
target_include_directories(simd_library_bench PRIVATE $<TARGET_PROPERTY:xsimd,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(simd_library_bench PRIVATE hwy::hwy ${SLEEF_LIBRARY})
# The lanes' runner at width 1 (bench/lanes_width1.cpp), compiled as the lanes' AVX2 TUs are.
target_sources(ensemble_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/lanes_width1.cpp)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/lanes_width1.cpp PROPERTIES COMPILE_OPTIONS "${COMANIP_AVX2_FLAGS}")
target_include_directories(ensemble_bench PRIVATE ${SLEEF_INCLUDE_DIR})
target_link_libraries(ensemble_bench PRIVATE ${SLEEF_LIBRARY})
