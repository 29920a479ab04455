# Benchmarks and experiments (see docs/RESULTS.md, format/FORMAT.md).
add_executable(sh_storage sh_storage.cpp)
target_compile_definitions(sh_storage PRIVATE PRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(sh_storage PRIVATE prt_io prt_pipeline draco::draco prtbake_warnings)

# The end-to-end harness: throughput, scaling, stages, growth, loader (docs/BENCHMARKS.md).
add_executable(prtbench prtbench.cpp)
target_compile_definitions(prtbench PRIVATE PRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(prtbench PRIVATE prt_io prt_pipeline embree draco::draco CLI11::CLI11 nlohmann_json::nlohmann_json
                                       prtbake_warnings)

# Google Benchmark microbenchmarks of the hot kernels.
add_executable(prt_kernels kernels.cpp)
target_link_libraries(prt_kernels PRIVATE prt_io prt_pipeline benchmark::benchmark prtbake_warnings)

# The per-side copies experiment (docs/RESULTS.md, bench/contact_experiment.sh).
add_executable(side_copies side_copies.cpp)
target_link_libraries(side_copies PRIVATE prt_io prt_pipeline CLI11::CLI11 nlohmann_json::nlohmann_json
                                          prtbake_warnings)

# The direction-set experiment (docs/BENCHMARKS.md, "Direction sets tried").
add_executable(direction_sets direction_sets.cpp)
target_compile_definitions(direction_sets PRIVATE PRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(direction_sets PRIVATE prt_io prt_pipeline CLI11::CLI11 nlohmann_json::nlohmann_json
                                             prtbake_warnings)
