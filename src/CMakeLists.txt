add_library(comanip
  comanip/model/parameters.cpp
  comanip/integrate/integrate.cpp
  comanip/io/config.cpp
  comanip/io/csv.cpp
  comanip/io/scenarios.cpp
  comanip/simulate.cpp
)
add_library(comanip::comanip ALIAS comanip)
target_include_directories(comanip PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_compile_features(comanip PUBLIC cxx_std_20)
target_link_libraries(comanip
  PUBLIC Eigen3::Eigen Boost::headers fmt::fmt
         SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
         SUNDIALS::sunlinsoldense_shared SUNDIALS::sunnonlinsolfixedpoint_shared
  PRIVATE tomlplusplus::tomlplusplus comanip_warnings)
