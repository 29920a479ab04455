# The bake's stages over the SoA scene: SH, directions, ray casting, transfer (and, later,
# scoring, refinement, compression).
add_library(prt_pipeline STATIC scene.cpp sh.cpp directions.cpp lighting.cpp raycast.cpp transfer.cpp
                                bake.cpp)
target_include_directories(prt_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_pipeline PUBLIC prts_status TBB::tbb PRIVATE embree prtbake_warnings)
