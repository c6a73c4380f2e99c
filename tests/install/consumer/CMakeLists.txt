# A tiny project built against an installed vbnoise (tests/install/test_install.sh).
cmake_minimum_required(VERSION 3.25)
project(vbnoise_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(vbnoise 0.1 REQUIRED)
add_executable(app main.cpp)
target_link_libraries(app PRIVATE vbnoise::vbnoise)
