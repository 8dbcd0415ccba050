# One thin file per subcommand; each defines add_<name>(CLI::App&) (see main.cpp).
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(comanip_cli ${cli_sources})
set_target_properties(comanip_cli PROPERTIES OUTPUT_NAME comanip)
target_link_libraries(comanip_cli PRIVATE comanip::comanip CLI11::CLI11 comanip_warnings)
if(COMANIP_MPI)
  target_link_libraries(comanip_cli PRIVATE MPI::MPI_CXX)
  target_compile_definitions(comanip_cli PRIVATE COMANIP_WITH_MPI)
endif()
