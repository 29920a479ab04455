# Foreign files in and out: mesh readers into the SoA Scene, EXR environment maps, PNG/EXR
# images, PLY and glTF export, a .prts file back as one mesh. Draco (glTF) and OpenEXR stay
# behind this library; of the pipeline it needs only the light core.
add_library(prt_io STATIC mesh_build.cpp obj.cpp ply.cpp off.cpp stl.cpp texture.cpp gltf.cpp builtin.cpp
                          atomic_file.cpp image_io.cpp png.cpp ply_export.cpp prts_scene.cpp gltf_export.cpp)
target_include_directories(prt_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_io PUBLIC prt_core PRIVATE prts_bounded_draco TBB::tbb draco::draco OpenEXR::OpenEXR PNG::PNG
                                                     nlohmann_json::nlohmann_json PkgConfig::STB prtbake_warnings)
