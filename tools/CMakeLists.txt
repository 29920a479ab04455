# The command-line tools over pipeline/ and io/: prtbake (the bake), prts (one file per
# subcommand in prts/), make_field (the large-scene generator); view/ is the library of pictures
# of a bake (renderer, reference, error and density views, captions) that tools and tests share.
add_library(prt_view STATIC view/render.cpp view/views.cpp view/figure.cpp view/glossy.cpp)
target_include_directories(prt_view PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_view PUBLIC prt_pipeline prt_io PRIVATE nlohmann_json::nlohmann_json prtbake_warnings)

add_library(prt_cli STATIC cli_common.cpp)
target_include_directories(prt_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_cli PUBLIC prts CLI11::CLI11 PRIVATE prt_core prt_io prtbake_warnings)

# prtbake runs alone or as the ranks of an MPI job (processes.cpp); MPI is built in when found.
add_executable(prtbake prtbake.cpp processes.cpp)
target_link_libraries(prtbake PRIVATE prt_io prt_view prt_cli CLI11::CLI11 nlohmann_json::nlohmann_json
                                      prtbake_warnings)
if(MPI_CXX_FOUND)
  target_compile_definitions(prtbake PRIVATE PRTBAKE_WITH_MPI)
  target_link_libraries(prtbake PRIVATE MPI::MPI_CXX)
endif()

add_executable(prts_tool prts/main.cpp prts/info.cpp prts/verify.cpp prts/extract.cpp prts/export.cpp
                         prts/view_setup.cpp prts/render.cpp prts/compare.cpp prts/light.cpp prts/serve.cpp)
set_target_properties(prts_tool PROPERTIES OUTPUT_NAME prts)
# `prts view` runs the web viewer's server from this checkout (PRTS_VIEWER overrides it).
target_compile_definitions(prts_tool PRIVATE PRTS_VIEWER_DIR="${PROJECT_SOURCE_DIR}/tools/viewer")
target_link_libraries(prts_tool PRIVATE prt_io prt_view prt_cli CLI11::CLI11 nlohmann_json::nlohmann_json
                                        prtbake_warnings)

# The large-scene generator (a field of mesh copies on terrain).
add_executable(make_field make_field.cpp)
target_link_libraries(make_field PRIVATE prt_io prt_cli CLI11::CLI11 prtbake_warnings)

# Installed (cmake --install BUILD --prefix P --component tools): the three tools, and the web viewer
# that `prts view` serves from P/share/prtbake/viewer: its page, reader and server, the parts of
# three and draco3d the page loads (from tools/viewer/node_modules, which tools/deps.sh fills), and
# the built-in lights' maps.
include(GNUInstallDirs)
install(TARGETS prtbake prts_tool make_field RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT tools)
set(viewer_install ${CMAKE_INSTALL_DATADIR}/prtbake/viewer)
install(DIRECTORY viewer/page viewer/src viewer/server DESTINATION ${viewer_install} COMPONENT tools)
install(FILES viewer/package.json viewer/README.md DESTINATION ${viewer_install} COMPONENT tools)
install(FILES ${PROJECT_SOURCE_DIR}/tests/data/studio.exr ${PROJECT_SOURCE_DIR}/tests/data/forest.exr
        DESTINATION ${viewer_install}/lights COMPONENT tools)
install(DIRECTORY viewer/node_modules/three/build DESTINATION ${viewer_install}/node_modules/three COMPONENT tools
        OPTIONAL)
install(DIRECTORY viewer/node_modules/three/examples/jsm DESTINATION ${viewer_install}/node_modules/three/examples
        COMPONENT tools OPTIONAL)
install(FILES viewer/node_modules/three/package.json DESTINATION ${viewer_install}/node_modules/three
        COMPONENT tools OPTIONAL)
install(DIRECTORY viewer/node_modules/draco3d DESTINATION ${viewer_install}/node_modules COMPONENT tools OPTIONAL)
