add_executable(comanip_cli main.cpp common.cpp simulate.cpp)
set_target_properties(comanip_cli PROPERTIES OUTPUT_NAME comanip)
target_link_libraries(comanip_cli PRIVATE comanip::comanip CLI11::CLI11 comanip_warnings)
