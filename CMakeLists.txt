cmake_minimum_required(VERSION 3.25)
project(prtbake VERSION 0.1.0 LANGUAGES CXX)

# Release unless told otherwise: CGAL warns on empty/Debug builds, and bakes are slow in Debug.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# TBB before CGAL: CGAL's config otherwise looks for TBB its own way.
find_package(TBB 2021 CONFIG REQUIRED COMPONENTS tbb)
find_package(embree 3.13 CONFIG REQUIRED)
find_package(CGAL 5.5 CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(Imath 3.1 CONFIG REQUIRED)
find_package(OpenEXR 3.1 CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3.11 CONFIG REQUIRED)
find_package(Eigen3 3.4 CONFIG REQUIRED)
# Optional: distributed baking (prtbake under mpirun or srun); without it prtbake runs alone.
# MPI's C API only: the deprecated C++ bindings' library would be loaded, and cost start-up time,
# on every run.
set(MPI_CXX_SKIP_MPICXX TRUE)
find_package(MPI COMPONENTS CXX)
# Debian's libstb-dev: stb's headers and a library with their implementations (textures).
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)

# Warnings are errors in our own code only; third-party headers come in as SYSTEM.
add_library(prtbake_warnings INTERFACE)
target_compile_options(prtbake_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                  -Wno-sign-conversion -Werror)

add_subdirectory(format)
add_subdirectory(pipeline)
add_subdirectory(io)
add_subdirectory(tools)

option(PRTBAKE_TESTS "Build the tests" ON)
if(PRTBAKE_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  add_subdirectory(tests)
endif()

option(PRTBAKE_BENCH "Build the benchmarks" ON)
if(PRTBAKE_BENCH)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
