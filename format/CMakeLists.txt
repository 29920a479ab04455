# The .prts format: the shared error type, the container layout, the Draco cluster codec, the
# writer and the readers. Depends on Draco and zstd only (no Embree, CGAL or TBB), so that runtime loaders
# can take it alone: `find_package(prts)` after `cmake --install`.

add_library(prts STATIC src/crc32c.cpp src/layout.cpp src/codec.cpp src/reader.cpp src/writer.cpp
                        src/sh_convention.cpp src/bounds.cpp src/sh.cpp src/glossy.cpp src/lightmap.cpp)
add_library(prts::prts ALIAS prts)
set_target_properties(prts PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(prts PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                       $<INSTALL_INTERFACE:include>)
target_compile_features(prts PUBLIC cxx_std_20)
find_package(Threads REQUIRED)
# Lightmap tiles are zstd frames (Debian's libzstd-dev).
find_package(zstd CONFIG REQUIRED)
target_link_libraries(prts PUBLIC draco::draco Threads::Threads PRIVATE zstd::libzstd_shared
                                  $<BUILD_INTERFACE:prtbake_warnings>)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS prts EXPORT prtsTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT prts)
install(DIRECTORY include/prts DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT prts)
install(EXPORT prtsTargets NAMESPACE prts:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prts COMPONENT prts)
configure_package_config_file(prtsConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/prtsConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prts)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/prtsConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/prtsConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/prtsConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/prts COMPONENT prts)

# The bounded Draco decoder (src/bounded_draco.h) for this tree's other untrusted Draco input, the
# glTF check in io/: a header of the build tree, never installed, not part of the loader's API.
add_library(prts_bounded_draco INTERFACE)
target_include_directories(prts_bounded_draco INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(prts_bounded_draco INTERFACE prts draco::draco)
