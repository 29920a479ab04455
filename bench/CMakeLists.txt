# Benchmarks: the end-to-end harness and the kernels' microbenchmarks (docs/BENCHMARKS.md); the
# one-off studies behind the documents are in experiments/.

# The end-to-end harness, one file per subcommand (prtbench/).
add_executable(prtbench prtbench/main.cpp prtbench/common.cpp prtbench/throughput.cpp prtbench/scaling.cpp
                        prtbench/stages.cpp prtbench/convergence.cpp prtbench/growth.cpp prtbench/loader.cpp
                        prtbench/stream.cpp prtbench/frontier.cpp prtbench/target.cpp)
target_compile_definitions(prtbench PRIVATE PRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(prtbench PRIVATE prt_io prt_pipeline prt_cli prt_view embree draco::draco CLI11::CLI11
                                       nlohmann_json::nlohmann_json prtbake_warnings)

# Google Benchmark microbenchmarks of the hot kernels.
add_executable(prt_kernels kernels.cpp)
target_link_libraries(prt_kernels PRIVATE prt_io prt_pipeline benchmark::benchmark prtbake_warnings)

add_subdirectory(experiments)
