# The reader fuzzer, built as its own project with clang: libFuzzer, AddressSanitizer and
# UndefinedBehaviorSanitizer (vptr off: it reports false positives across the uninstrumented
# Draco library). Run through tests/fuzz/run.sh.
cmake_minimum_required(VERSION 3.25)
project(prts_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(draco CONFIG REQUIRED)
set(root ${CMAKE_CURRENT_SOURCE_DIR}/../..)
add_executable(prts_reader_fuzz prts_reader_fuzz.cpp ${root}/format/src/crc32c.cpp ${root}/format/src/layout.cpp
                                ${root}/format/src/codec.cpp ${root}/format/src/reader.cpp)
target_include_directories(prts_reader_fuzz PRIVATE ${root} ${root}/format/include)
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all)
target_compile_options(prts_reader_fuzz PRIVATE ${sanitizers} -g -O1 -Wall -Wextra -Werror)
target_link_options(prts_reader_fuzz PRIVATE ${sanitizers})
target_link_libraries(prts_reader_fuzz PRIVATE draco::draco)
