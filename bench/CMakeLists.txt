find_package(benchmark REQUIRED)
add_executable(bench_vb_fit bench_vb_fit.cpp)
target_link_libraries(bench_vb_fit PRIVATE vbnoise vbnoise_oracle benchmark::benchmark_main)

# End to end on the merged Stanford bunny (skips when ../shared/data is absent).
add_executable(bench_bunny bench_bunny.cpp)
target_link_libraries(bench_bunny PRIVATE vbnoise fmt::fmt TBB::tbb)

# Time and peak RSS against n, in memory, tiled (out of core) and under mpirun.
add_executable(bench_scale bench_scale.cpp)
target_link_libraries(bench_scale PRIVATE fmt::fmt)
