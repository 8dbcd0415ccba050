# A user's own project against an installed comanip (tests/install/check.sh):
#   cmake -S tests/install -B B -DCMAKE_PREFIX_PATH=P && cmake --build B && B/example
cmake_minimum_required(VERSION 3.25)
project(comanip_example LANGUAGES CXX)
find_package(comanip CONFIG REQUIRED)
add_executable(example example.cpp)
target_link_libraries(example PRIVATE comanip::comanip)
