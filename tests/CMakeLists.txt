include(GoogleTest)

function(prt_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE prt_io prt_view prt_cli GTest::gtest_main prtbake_warnings)
  target_compile_definitions(${name} PRIVATE PRT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

prt_test(sh_test)
prt_test(transfer_test)
prt_test(io_test)
prt_test(render_test)
prt_test(refine_test)
prt_test(bake_test)
prt_test(format_test)
prt_test(view_test)

# The CLI's contract: help works, bad input exits 2 with a message, outputs appear.
add_test(NAME cli.help COMMAND prtbake --help)
add_test(NAME cli.missing_input COMMAND prtbake /nonexistent/mesh.obj --quiet)
set_tests_properties(cli.missing_input PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_lmax COMMAND prtbake --lmax 99)
set_tests_properties(cli.bad_lmax PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_albedo COMMAND prtbake --albedo 2,0,0 --quiet)
set_tests_properties(cli.bad_albedo PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.bad_env COMMAND prtbake --env constant:x --quiet)
set_tests_properties(cli.bad_env PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.exit_code_is_2 COMMAND sh -c "$<TARGET_FILE:prtbake> /nonexistent.obj --quiet; test $? -eq 2")
add_test(NAME cli.demo_bake
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:prtbake> --rays 128 --quiet --render $d/a.png --export-ply $d/a.ply --stats $d/a.json -o $d/a.prts && test -s $d/a.prts && test -s $d/a.png && test -s $d/a.ply && grep -q rays_cast $d/a.json")
add_test(NAME cli.bad_estimator COMMAND prtbake --budget 500 --estimator bogus)
set_tests_properties(cli.bad_estimator PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.uniform_needs_budget COMMAND prtbake --uniform --quiet)
set_tests_properties(cli.uniform_needs_budget PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.negative_tolerance COMMAND prtbake --tolerance -1)
set_tests_properties(cli.negative_tolerance PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.refined_bake
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:prtbake> --rays 64 --budget 1000 --measure 500 --quiet --render $d/a.png --wireframe --stats $d/a.json -o $d/a.prts && grep -q transfer_rms $d/a.json && grep -q '\"rounds\"' $d/a.json")
# Byte-identical output for 1 and 2 threads, through the whole CLI (refinement, clustering and
# the parallel encoder included).
add_test(NAME cli.threads_identical_output
         COMMAND sh -c "d=$(mktemp -d) && for t in 1 2; do $<TARGET_FILE:prtbake> builtin:sphere-on-plane --rays 128 --budget 2000 --threads $t --quiet --cluster-vertices 500 --export-ply $d/$t.ply -o $d/$t.prts || exit 1; done && cmp $d/1.ply $d/2.ply && cmp $d/1.prts $d/2.prts")
# What the graph runs beside compression (the final BVH, for --render) does not change the file.
add_test(NAME cli.render_does_not_change_the_file
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:prtbake> --rays 64 --budget 1500 --quiet -o $d/a.prts && $<TARGET_FILE:prtbake> --rays 64 --budget 1500 --quiet --render $d/a.png --wireframe -o $d/b.prts && cmp $d/a.prts $d/b.prts && test -s $d/a.png")

# The .prts outputs through the command-line tools.
add_test(NAME prts.help COMMAND prts_tool --help)
add_test(NAME prts.info_help COMMAND prts_tool info --help)
foreach(case default_name info_json verify_rejects_damage extract_draco_decoder export_matches_prtbake
             no_partial_output bad_files render_outputs compare_json render_bad_args)
  add_test(NAME prts.${case} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/format_cli.sh ${case}
                                     $<TARGET_FILE:prtbake> $<TARGET_FILE:prts_tool>)
endforeach()
# The loader as an installed package, used by a separate CMake project (docs/loader-example).
add_test(NAME prts.installed_package
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}
                 $<TARGET_FILE:prtbake>)
# The reader under libFuzzer with ASan + UBSan, for a bounded time (its own clang build).
add_test(NAME prts.fuzz_reader COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh ${CMAKE_BINARY_DIR}
                                       $<TARGET_FILE:prtbake> 30)
set_tests_properties(prts.fuzz_reader PROPERTIES TIMEOUT 300)
# prts export -o .glb validates with the Khronos glTF validator (npm, installed on first use).
add_test(NAME prts.gltf_validates COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gltf_test.sh ${CMAKE_BINARY_DIR}
                                          $<TARGET_FILE:prtbake> $<TARGET_FILE:prts_tool>)

# The benchmark harness runs and reports what its JSON promises (no timing is asserted).
add_test(NAME bench.prtbench_smoke
         COMMAND sh -c "d=$(mktemp -d) && b=$<TARGET_FILE:prtbench> && m=builtin:sphere-on-plane && $b throughput --mesh $m --rays 16 --repeats 1 --json > $d/t.json && grep -q raw_mrays_per_s $d/t.json && grep -q transfer_mrays_per_s $d/t.json && grep -q '\"ratio\"' $d/t.json && $b stages --mesh $m --rays 16 --budget 2000 --json | grep -q not_ray_casting_share && $b scaling --mesh $m --rays 16 --budget 2000 --json | grep -q speedup_2 && $b loader --mesh $m --budget 3000 --repeats 1 --json | grep -q overhead_vs_draco_same_payload")
# The large-scene generator's output bakes and verifies (small here); --max-memory refuses cleanly.
add_test(NAME tools.make_field_bakes
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:make_field> ${CMAKE_CURRENT_SOURCE_DIR}/data/suzanne-draco.glb -o $d/f.obj --rows 3 --terrain 16 && $<TARGET_FILE:prtbake> $d/f.obj --rays 16 --quiet -o $d/f.prts --cluster-vertices 2000 && $<TARGET_FILE:prts_tool> verify $d/f.prts")
# When memory does run out (here under a 600 MB address-space limit), the bake ends with a message
# and exit 2, and unwinding removes the temporary output: no core dump, no partial file.
add_test(NAME cli.out_of_memory_is_reported
         COMMAND sh -c "d=$(mktemp -d) && (ulimit -v 600000; $<TARGET_FILE:prtbake> builtin:sphere --budget 30000000 --rays 16 --transfer unshadowed --uniform --min-edge 0 --max-depth 60 --max-memory 100000 --quiet -o $d/x.prts 2> $d/err; test $? -eq 2) && grep -q 'out of memory' $d/err && test -z \"$(ls $d | grep prts)\"")
add_test(NAME cli.max_memory_refuses
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:prtbake> --max-memory 1 --quiet -o $d/x.prts; test $? -eq 2 && test ! -e $d/x.prts")
