# libFuzzer harnesses, one per reader plus the estimate pipeline (VBNOISE_BUILD_FUZZERS=ON, clang
# only; the top level adds -fsanitize=fuzzer-no-link,address,undefined everywhere). Run them
# with scripts/fuzz.sh; dict/ holds the format keywords, make_seeds.cpp the seed corpora.
set(VBNOISE_FUZZERS fuzz_ply fuzz_text fuzz_off fuzz_las fuzz_pcd fuzz_pcd_lzf fuzz_conf
    fuzz_estimate fuzz_point_stream)
foreach(name IN LISTS VBNOISE_FUZZERS)
  add_executable(${name} ${name}.cpp)
  # formats.hpp: the readers' byte-level entry points, so that no file is needed.
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src/io)
  target_link_libraries(${name} PRIVATE vbnoise)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(vbnoise_fuzz_seeds make_seeds.cpp)
target_include_directories(vbnoise_fuzz_seeds PRIVATE ${LZF_INCLUDE_DIR})
target_link_libraries(vbnoise_fuzz_seeds PRIVATE vbnoise ${LZF_LIBRARY})

# What scripts/fuzz.sh builds: the harnesses and the seed writer, not the CLI.
add_custom_target(vbnoise_fuzzers DEPENDS ${VBNOISE_FUZZERS} vbnoise_fuzz_seeds)
