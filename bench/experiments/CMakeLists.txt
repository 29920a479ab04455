# The studies' programs (README.md says which document each backs).
add_executable(sh_storage sh_storage.cpp)
target_compile_definitions(sh_storage PRIVATE PRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(sh_storage PRIVATE prt_io prt_pipeline draco::draco prtbake_warnings)

add_executable(side_copies side_copies.cpp)
target_link_libraries(side_copies PRIVATE prt_io prt_pipeline CLI11::CLI11 nlohmann_json::nlohmann_json
                                          prtbake_warnings)

add_executable(direction_sets direction_sets.cpp)
target_compile_definitions(direction_sets PRIVATE PRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(direction_sets PRIVATE prt_io prt_pipeline CLI11::CLI11 nlohmann_json::nlohmann_json
                                             prtbake_warnings)

add_executable(glossy_scene glossy_scene.cpp)
target_link_libraries(glossy_scene PRIVATE prt_io prt_view CLI11::CLI11 nlohmann_json::nlohmann_json prtbake_warnings)
