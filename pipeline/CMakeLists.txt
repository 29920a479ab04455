# The bake, in the order the data flows: core (the SoA scene, SH, directions, environments) ->
# light (projection) -> transfer (Embree ray casting) -> refine (scoring, bisection, the loop) ->
# fit (least-squares vertex values; the one Eigen unit) -> texel (lightmap atlas, texel transfer) ->
# measure -> compress (clusters, the .prts writer); bake.cpp runs them as one task graph and describe.cpp says what it made.

# The light core: plain data and maths, no Embree, CGAL or TBB. io/ and loader-side code link it.
add_library(prt_core STATIC core/scene.cpp core/directions.cpp core/environment.cpp core/utf8.cpp)
target_include_directories(prt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_core PUBLIC prts PRIVATE prtbake_warnings)

# CGAL (and its -frounding-math) is confined to the one predicates translation unit.
add_library(prt_predicates STATIC refine/predicates.cpp)
target_include_directories(prt_predicates PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_predicates PUBLIC prt_core PRIVATE CGAL::CGAL prtbake_warnings)

add_library(prt_pipeline STATIC light.cpp transfer/raycast.cpp transfer/context.cpp transfer/sectors.cpp
                                transfer/spatial_order.cpp transfer/transfer.cpp transfer/matrix.cpp transfer/bounce.cpp refine/scoring.cpp
                                refine/bisection.cpp refine/refine.cpp fit/least_squares.cpp measure.cpp target.cpp
                                texel/atlas.cpp texel/texels.cpp compress/cluster.cpp compress/cpca.cpp compress/compress.cpp glossy.cpp bake.cpp describe.cpp)
target_include_directories(prt_pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(prt_pipeline PUBLIC prt_core prts TBB::tbb nlohmann_json::nlohmann_json
                                   PRIVATE prt_predicates embree Eigen3::Eigen prtbake_warnings)
target_compile_definitions(prt_pipeline PRIVATE PRTBAKE_VERSION="${PROJECT_VERSION}")
