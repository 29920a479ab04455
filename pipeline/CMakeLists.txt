# The bake's stages over the SoA scene: SH, directions, ray casting, transfer (and, later,
# scoring, refinement, compression: clustering and streaming .prts writing).
add_library(prt_pipeline STATIC scene.cpp sh.cpp directions.cpp lighting.cpp raycast.cpp transfer.cpp
                                scoring.cpp refine.cpp measure.cpp bake.cpp
                                cluster.cpp compress.cpp)
# CGAL (and its -frounding-math) is confined to the one predicates translation unit.
add_library(prt_predicates STATIC predicates.cpp)
target_include_directories(prt_predicates PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_predicates PRIVATE CGAL::CGAL prtbake_warnings)
target_include_directories(prt_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_pipeline PUBLIC prts TBB::tbb PRIVATE prt_predicates embree prtbake_warnings)
