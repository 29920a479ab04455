# A runtime loader's view of prtbake's output: a separate project that uses only the installed
# prts package (no Embree, CGAL or TBB). Build it with
#   cmake --install build --prefix /tmp/prts --component prts
#   cmake -S docs/loader-example -B /tmp/example -DCMAKE_PREFIX_PATH=/tmp/prts && cmake --build /tmp/example
cmake_minimum_required(VERSION 3.25)
project(prts_loader_example LANGUAGES CXX)
find_package(prts 0.1 CONFIG REQUIRED)
add_executable(stream_clusters stream_clusters.cpp)
target_link_libraries(stream_clusters PRIVATE prts::prts)
