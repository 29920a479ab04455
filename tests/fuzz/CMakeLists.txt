# The fuzzers, built as their own project with clang: libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer (vptr off: it reports false positives across the uninstrumented
# Draco library). The .prts reader's (whole files, Draco payloads behind intact framing, lightmap
# tiles) and the loaders'. Run through tests/fuzz/run.sh.
cmake_minimum_required(VERSION 3.25)
project(prts_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(draco CONFIG REQUIRED)
find_package(zstd CONFIG REQUIRED)
find_package(TBB 2021 CONFIG REQUIRED COMPONENTS tbb)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
find_package(Imath 3.1 CONFIG REQUIRED)
find_package(OpenEXR 3.1 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all)

# fuzz_target(NAME SOURCES ... LIBRARIES ...): NAME.cpp plus the project sources it exercises.
function(fuzz_target name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;LIBRARIES")
  list(TRANSFORM arg_SOURCES PREPEND ${root}/)
  add_executable(${name} ${name}.cpp ${arg_SOURCES})
  target_include_directories(${name} PRIVATE ${root} ${root}/format/include ${root}/format/src)
  target_compile_options(${name} PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
  target_link_options(${name} PRIVATE ${sanitizers})
  target_link_libraries(${name} PRIVATE ${arg_LIBRARIES})
endfunction()

set(reader_sources format/src/bounds.cpp format/src/crc32c.cpp format/src/layout.cpp format/src/codec.cpp format/src/reader.cpp
                   format/src/lightmap.cpp)
set(mesh_sources io/obj.cpp io/ply.cpp io/off.cpp io/stl.cpp io/texture.cpp io/png.cpp io/mesh_build.cpp io/builtin.cpp io/gltf.cpp
                 pipeline/core/scene.cpp)
set(mesh_libraries TBB::tbb draco::draco nlohmann_json::nlohmann_json PkgConfig::STB PNG::PNG)
fuzz_target(prts_reader_fuzz SOURCES ${reader_sources} LIBRARIES draco::draco zstd::libzstd_shared)
fuzz_target(geom_payload_fuzz SOURCES ${reader_sources} LIBRARIES draco::draco zstd::libzstd_shared)
fuzz_target(tile_payload_fuzz SOURCES format/src/lightmap.cpp LIBRARIES zstd::libzstd_shared)
fuzz_target(mesh_loader_fuzz SOURCES ${mesh_sources} LIBRARIES ${mesh_libraries})
fuzz_target(gltf_loader_fuzz SOURCES ${mesh_sources} LIBRARIES ${mesh_libraries})
fuzz_target(texture_fuzz SOURCES ${mesh_sources} LIBRARIES ${mesh_libraries})
fuzz_target(exr_loader_fuzz SOURCES io/image_io.cpp io/png.cpp io/atomic_file.cpp pipeline/core/environment.cpp format/src/sh.cpp
            LIBRARIES OpenEXR::OpenEXR PNG::PNG)
