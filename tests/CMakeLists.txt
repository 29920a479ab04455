include(GoogleTest)

function(prt_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE prt_io prt_render GTest::gtest_main prtbake_warnings)
  target_compile_definitions(${name} PRIVATE PRT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

prt_test(sh_test)
prt_test(transfer_test)
prt_test(io_test)
prt_test(render_test)
prt_test(refine_test)
prt_test(format_test)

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
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:prtbake> --rays 128 --quiet --render $d/a.png --export-ply $d/a.ply --stats $d/a.json && test -s $d/a.png && test -s $d/a.ply && grep -q rays_cast $d/a.json")
add_test(NAME cli.bad_estimator COMMAND prtbake --budget 500 --estimator bogus)
set_tests_properties(cli.bad_estimator PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.uniform_needs_budget COMMAND prtbake --uniform --quiet)
set_tests_properties(cli.uniform_needs_budget PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.negative_tolerance COMMAND prtbake --tolerance -1)
set_tests_properties(cli.negative_tolerance PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.refined_bake
         COMMAND sh -c "d=$(mktemp -d) && $<TARGET_FILE:prtbake> --rays 64 --budget 1000 --measure 500 --quiet --render $d/a.png --wireframe --stats $d/a.json && grep -q transfer_rms $d/a.json && grep -q '\"rounds\"' $d/a.json")
# Byte-identical output for 1 and 2 threads, through the whole CLI (refinement included).
add_test(NAME cli.threads_identical_output
         COMMAND sh -c "d=$(mktemp -d) && for t in 1 2; do $<TARGET_FILE:prtbake> builtin:sphere-on-plane --rays 128 --budget 2000 --threads $t --quiet --export-ply $d/$t.ply || exit 1; done && cmp $d/1.ply $d/2.ply")
