# Benchmarks and experiments (see docs/RESULTS.md, format/FORMAT.md).
add_executable(sh_storage sh_storage.cpp)
target_link_libraries(sh_storage PRIVATE prt_io draco::draco prtbake_warnings)
