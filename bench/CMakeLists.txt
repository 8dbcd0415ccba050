# Google Benchmark programs (Debian libbenchmark-dev); built with -DCOMANIP_BUILD_BENCH=ON.
comanip_require(benchmark libbenchmark-dev)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE comanip::comanip benchmark::benchmark comanip_warnings)
endforeach()
