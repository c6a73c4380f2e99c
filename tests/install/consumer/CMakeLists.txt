# A tiny project built against an installed vbnoise (tests/install/test_install.sh). It sets no
# C++ standard and no include folders of its own: the imported target must carry them.
cmake_minimum_required(VERSION 3.25)
project(vbnoise_consumer LANGUAGES CXX)
find_package(vbnoise 0.1 REQUIRED)
add_compile_options(-Wall -Wextra -Werror)
add_executable(app main.cpp)
target_link_libraries(app PRIVATE vbnoise::vbnoise)
# The README's library example, taken from README.md by the test: built, not run (it reads
# files that are not there).
if(README_EXAMPLE)
  add_executable(readme_example ${README_EXAMPLE})
  target_link_libraries(readme_example PRIVATE vbnoise::vbnoise)
endif()
