# libFuzzer targets (COMANIP_FUZZ, on in the clang `asan` preset): the whole tree is
# compiled with -fsanitize=fuzzer-no-link,address,undefined by the preset; only
# the targets link libFuzzer's main. scripts/fuzz.sh runs them from fuzz/corpus.
add_executable(config_fuzz config_fuzz.cpp)
target_link_libraries(config_fuzz PRIVATE comanip::comanip comanip_warnings)
target_link_options(config_fuzz PRIVATE -fsanitize=fuzzer)

add_executable(cli_fuzz cli_fuzz.cpp ${PROJECT_SOURCE_DIR}/analysis/main.cpp)
target_compile_definitions(cli_fuzz PRIVATE COMANIP_NO_MAIN)
target_link_libraries(cli_fuzz PRIVATE comanip_commands comanip_warnings)
target_link_options(cli_fuzz PRIVATE -fsanitize=fuzzer)

add_executable(certificate_fuzz certificate_fuzz.cpp)
target_link_libraries(certificate_fuzz PRIVATE comanip::comanip comanip_warnings)
target_link_options(certificate_fuzz PRIVATE -fsanitize=fuzzer)

add_executable(reach_certificate_fuzz reach_certificate_fuzz.cpp)
target_link_libraries(reach_certificate_fuzz PRIVATE comanip::comanip comanip_warnings)
target_link_options(reach_certificate_fuzz PRIVATE -fsanitize=fuzzer)
