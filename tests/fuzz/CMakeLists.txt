# The fuzzers, built as their own project with clang: libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer (vptr off: it reports false positives across the uninstrumented
# Draco library). The .prts reader's (whole files, and Draco payloads behind intact framing) and the loaders'. Run through tests/fuzz/run.sh.
cmake_minimum_required(VERSION 3.25)
project(prts_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(draco CONFIG REQUIRED)
find_package(TBB 2021 CONFIG REQUIRED COMPONENTS tbb)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_executable(prts_reader_fuzz prts_reader_fuzz.cpp ${root}/format/src/crc32c.cpp ${root}/format/src/layout.cpp
                                ${root}/format/src/codec.cpp ${root}/format/src/reader.cpp)
target_include_directories(prts_reader_fuzz PRIVATE ${root} ${root}/format/include)
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all)
target_compile_options(prts_reader_fuzz PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
target_link_options(prts_reader_fuzz PRIVATE ${sanitizers})
target_link_libraries(prts_reader_fuzz PRIVATE draco::draco)

add_executable(geom_payload_fuzz geom_payload_fuzz.cpp ${root}/format/src/crc32c.cpp ${root}/format/src/layout.cpp
                                 ${root}/format/src/codec.cpp ${root}/format/src/reader.cpp)
target_include_directories(geom_payload_fuzz PRIVATE ${root} ${root}/format/include)
target_compile_options(geom_payload_fuzz PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
target_link_options(geom_payload_fuzz PRIVATE ${sanitizers})
target_link_libraries(geom_payload_fuzz PRIVATE draco::draco)

add_executable(mesh_loader_fuzz mesh_loader_fuzz.cpp ${root}/io/obj.cpp ${root}/io/ply.cpp ${root}/io/off.cpp
                                ${root}/io/mesh_build.cpp ${root}/io/builtin.cpp ${root}/io/gltf.cpp ${root}/io/gltf_check.cpp
                                ${root}/pipeline/core/scene.cpp)
target_include_directories(mesh_loader_fuzz PRIVATE ${root} ${root}/format/include)
target_compile_options(mesh_loader_fuzz PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
target_link_options(mesh_loader_fuzz PRIVATE ${sanitizers})
target_link_libraries(mesh_loader_fuzz PRIVATE TBB::tbb draco::draco nlohmann_json::nlohmann_json)

find_package(Imath 3.1 CONFIG REQUIRED)
find_package(OpenEXR 3.1 CONFIG REQUIRED)
find_package(PNG REQUIRED)
add_executable(exr_loader_fuzz exr_loader_fuzz.cpp ${root}/io/image_io.cpp ${root}/io/atomic_file.cpp
                               ${root}/pipeline/core/environment.cpp ${root}/pipeline/core/sh.cpp)
target_include_directories(exr_loader_fuzz PRIVATE ${root} ${root}/format/include)
target_compile_options(exr_loader_fuzz PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
target_link_options(exr_loader_fuzz PRIVATE ${sanitizers})
target_link_libraries(exr_loader_fuzz PRIVATE OpenEXR::OpenEXR PNG::PNG)

add_executable(gltf_loader_fuzz gltf_loader_fuzz.cpp ${root}/io/gltf.cpp ${root}/io/gltf_check.cpp
                                ${root}/io/mesh_build.cpp ${root}/io/obj.cpp ${root}/io/ply.cpp ${root}/io/off.cpp
                                ${root}/io/builtin.cpp ${root}/pipeline/core/scene.cpp)
target_include_directories(gltf_loader_fuzz PRIVATE ${root} ${root}/format/include)
target_compile_options(gltf_loader_fuzz PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
target_link_options(gltf_loader_fuzz PRIVATE ${sanitizers})
target_link_libraries(gltf_loader_fuzz PRIVATE TBB::tbb draco::draco nlohmann_json::nlohmann_json)
