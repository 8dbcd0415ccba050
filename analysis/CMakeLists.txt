# One thin file per subcommand; each defines add_<name>(CLI::App&) (see main.cpp).
# The subcommands are a static library so that the CLI fuzz target (fuzz/) can
# link them with main.cpp compiled without main().
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(comanip_commands STATIC ${cli_sources})
target_link_libraries(comanip_commands PUBLIC comanip::comanip CLI11::CLI11 PRIVATE comanip_warnings)
# CLI11 (header-only) and the config layer, parsed once for the ten subcommand files.
target_precompile_headers(comanip_commands PRIVATE <CLI/CLI.hpp> <fmt/format.h>
                          "${PROJECT_SOURCE_DIR}/src/comanip/io/config.hpp")
# and compiled five files per translation unit: each file alone costs about 5 s of CPU for
# the precompiled header and CLI11's instantiations before its own code (GCC 12, -O3: the
# ten files 80 s one by one, 26 s in two batches of five; docs/performance.md "Build time").
# Their helpers live in unnamed namespaces, so two files must not define the same name.
set_target_properties(comanip_commands PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 5)
# Where `comanip reproduce` and `forcemap --plot` find the studies (analysis/common.cpp):
# installed beside bin/, else this source tree.
file(RELATIVE_PATH studies_rel ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/comanip/studies)
target_compile_definitions(comanip_commands PRIVATE COMANIP_STUDIES_SOURCE_DIR="${PROJECT_SOURCE_DIR}/studies"
                                                   COMANIP_STUDIES_INSTALL_REL="${studies_rel}")
if(COMANIP_MPI)
  target_link_libraries(comanip_commands PUBLIC MPI::MPI_CXX)
  target_compile_definitions(comanip_commands PRIVATE COMANIP_WITH_MPI)
endif()
add_executable(comanip_cli main.cpp)
set_target_properties(comanip_cli PROPERTIES OUTPUT_NAME comanip)
target_link_libraries(comanip_cli PRIVATE comanip_commands comanip_warnings)
