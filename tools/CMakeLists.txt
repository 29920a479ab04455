# Thin command-line tools over pipeline/ and io/, and the renderer they share.
add_library(prt_render STATIC render.cpp cli_common.cpp figure.cpp bake_view.cpp)
target_include_directories(prt_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_render PUBLIC prt_pipeline PRIVATE prtbake_warnings)

add_executable(prtbake prtbake.cpp)
target_link_libraries(prtbake PRIVATE prt_io prt_render CLI11::CLI11 nlohmann_json::nlohmann_json
                                      prtbake_warnings)
target_compile_definitions(prtbake PRIVATE PRTBAKE_VERSION="${PROJECT_VERSION}")

add_executable(prts_tool prts.cpp)
set_target_properties(prts_tool PROPERTIES OUTPUT_NAME prts)
target_link_libraries(prts_tool PRIVATE prt_io prt_render CLI11::CLI11 nlohmann_json::nlohmann_json prtbake_warnings)

# The large-scene generator (a field of mesh copies on terrain).
add_executable(make_field make_field.cpp)
target_link_libraries(make_field PRIVATE prt_io prt_render CLI11::CLI11 prtbake_warnings)
