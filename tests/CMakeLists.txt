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
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

foreach(dir model integrate io cli analysis)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(sources)
    comanip_test(${dir}_tests ${sources})
    add_dependencies(${dir}_tests comanip_cli)
  endif()
endforeach()

# The per-ISA lanes share no function with plain x86-64 code (integrate/batch.hpp).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_test(NAME Lanes.IsaObjectsShareNoFunction
           COMMAND bash ${CMAKE_SOURCE_DIR}/scripts/check-lane-symbols.sh "$<TARGET_OBJECTS:comanip>")
endif()
