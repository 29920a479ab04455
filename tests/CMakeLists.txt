include(GoogleTest)

function(prt_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE prt_io prt_view prt_cli GTest::gtest_main prtbake_warnings)
  target_compile_definitions(${name} PRIVATE PRT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

prt_test(sh_test)
prt_test(sh_convention_test)
prt_test(transfer_test)
prt_test(io_test)
prt_test(mesh_build_test)
prt_test(gltf_reader_test)
prt_test(render_test)
prt_test(refine_test)
prt_test(bake_test)
prt_test(bounce_test)
prt_test(format_test)
# format_test measures what Draco allocates on hostile payloads.
target_sources(format_test PRIVATE allocation_probe.cpp)
prt_test(view_test)
prt_test(scoring_test)
prt_test(cluster_test)
prt_test(least_squares_test)
prt_test(glossy_test)
prt_test(cpca_test)
prt_test(glossy_file_test)
prt_test(texel_test)
prt_test(texel_file_test)
find_package(zstd CONFIG REQUIRED)
target_link_libraries(texel_file_test PRIVATE zstd::libzstd_shared)

# The CLI's contract, one case each (tests/cli.sh): help works, bad input exits exactly 2 with a
# message naming it, outputs appear, output does not depend on the thread count.
foreach(case help bad_input demo_bake refined_bake threads_identical_output render_does_not_change_the_file
             out_of_memory_is_reported max_memory_refuses prtbench_smoke make_field_bakes shipped_data_bakes
             vertex_values outputs_are_not_inputs odd_arguments temporaries special_files extreme_coordinates hostile_exr hostile_gltf
             small_things light exported_colours batch real_assets names_not_utf8
             overflowing_lights target_error glossy glossy_material texels)
  add_test(NAME cli.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli.sh ${case} $<TARGET_FILE:prtbake>
                                    $<TARGET_FILE:prts_tool> $<TARGET_FILE:prtbench> $<TARGET_FILE:make_field>
                                    ${CMAKE_CURRENT_SOURCE_DIR}/data)
endforeach()

# The .prts outputs through the command-line tools.
add_test(NAME prts.help COMMAND prts_tool --help)
add_test(NAME prts.info_help COMMAND prts_tool info --help)
foreach(case default_name info_json sh_bytes_measured_on_request verify_rejects_damage verify_many light_image extract_draco_decoder export_matches_prtbake
             no_partial_output bad_files render_outputs compare_json render_bad_args)
  add_test(NAME prts.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format_cli.sh ${case}
                                     $<TARGET_FILE:prtbake> $<TARGET_FILE:prts_tool>)
endforeach()
# The loader as an installed package, used by a separate CMake project (docs/loader-example).
add_test(NAME prts.installed_package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                 $<TARGET_FILE:prtbake>)
# The .prts reader, the mesh loaders and the EXR loader under libFuzzer with ASan + UBSan, each for a
# bounded time (their own clang build, tests/fuzz).
add_test(NAME fuzz.reader_and_loaders COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh ${CMAKE_BINARY_DIR}
                                       $<TARGET_FILE:prtbake> 30)
set_tests_properties(fuzz.reader_and_loaders PROPERTIES TIMEOUT 500)
# prts export -o .glb validates with the Khronos glTF validator (npm, installed on first use).
add_test(NAME prts.gltf_validates COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gltf_test.sh ${CMAKE_BINARY_DIR}
                                          $<TARGET_FILE:prtbake> $<TARGET_FILE:prts_tool>)
# The web viewer (tools/viewer): its .prts reader against prts export and prts verify, the server,
# and the page in a real browser.
foreach(suite reader damage sh glossy server browser gltf)
  add_test(NAME viewer.${suite} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh $<TARGET_FILE:prtbake>
                                        $<TARGET_FILE:prts_tool> ${suite})
endforeach()
set_tests_properties(viewer.browser viewer.gltf PROPERTIES TIMEOUT 400)
# Distributed baking: prtbake under mpirun, byte-identical to one process (tests/mpi_test.sh).
find_program(MPIRUN mpirun)
if(MPI_CXX_FOUND AND MPIRUN)
  foreach(case box_refined bunny texels target_error glossy clusters_bounces_measure stats_agree bad_input batch_refused one_rank_fails
               killed_rank)
    add_test(NAME mpi.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi_test.sh ${case} $<TARGET_FILE:prtbake>
                                      ${CMAKE_CURRENT_SOURCE_DIR}/data)
  endforeach()
  # The ranks share this machine's cores with each other and the other tests.
  set_tests_properties(mpi.clusters_bounces_measure mpi.killed_rank PROPERTIES RUN_SERIAL TRUE)
endif()
