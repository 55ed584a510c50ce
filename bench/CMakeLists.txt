find_package(benchmark REQUIRED)

# Every benchmark binary is also a ctest in smoke mode (a few iterations), so none rots.
function(snowglobe_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE snowglobe::snowglobe benchmark::benchmark)
  snowglobe_set_warnings(${name})
  snowglobe_strict_fp(${name})
  add_test(NAME ${name}.smoke COMMAND ${name} --benchmark_min_time=0.001)
  set_tests_properties(${name}.smoke PROPERTIES LABELS bench ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1)
endfunction()

snowglobe_add_benchmark(bench_predicates predicates/bench_predicates.cpp)
target_link_libraries(bench_predicates PRIVATE snowglobe_test_support)

snowglobe_add_benchmark(bench_delaunay core/bench_delaunay.cpp)
if(SNOWGLOBE_WITH_CGAL)
  find_package(CGAL QUIET)
  if(CGAL_FOUND)
    message(STATUS "CGAL ${CGAL_VERSION} found: side-by-side Delaunay benchmarks enabled")
    target_link_libraries(bench_delaunay PRIVATE CGAL::CGAL)
    target_compile_definitions(bench_delaunay PRIVATE SNOWGLOBE_HAVE_CGAL)
  endif()
endif()

snowglobe_add_benchmark(bench_solver solver/bench_solver.cpp)

# The refinement table (issue 5): a plain program (each row is one long run, not a
# micro-benchmark), smoke-tested like the others.
add_executable(bench_refine refine/bench_refine.cpp)
target_link_libraries(bench_refine PRIVATE snowglobe::snowglobe)
snowglobe_set_warnings(bench_refine)
snowglobe_strict_fp(bench_refine)
add_test(NAME bench_refine.smoke COMMAND bench_refine)
set_tests_properties(bench_refine.smoke PROPERTIES LABELS bench ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1)
add_test(NAME bench_refine.vertex_ratio.smoke COMMAND bench_refine --vertex-ratio 1.4,2)
set_tests_properties(bench_refine.vertex_ratio.smoke PROPERTIES LABELS bench ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1)
# Issue 5's three targets together: a verdict row for each variant, down to the last input's retries.
add_test(NAME bench_refine.targets.smoke COMMAND bench_refine --targets 1.4)
set_tests_properties(bench_refine.targets.smoke PROPERTIES LABELS bench ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1
  PASS_REGULAR_EXPRESSION "\\| sphere hull [^|]* \\| 1.4 \\| dihedral >= 10, 3 retries \\| [0-9]+ \\([0-9]+\\) \\|[^\n]*\\| (met|not met) \\|\n")
add_test(NAME bench_refine.two_tables COMMAND bench_refine --targets 1.4 --vertex-ratio 1.4)
set_tests_properties(bench_refine.two_tables PROPERTIES LABELS bench PASS_REGULAR_EXPRESSION "two tables: ask for one" ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1)
# Filters that match nothing are refused (exit 2, a message) rather than printing an empty table.
add_test(NAME bench_refine.bad_input COMMAND bench_refine --input no-such-input)
set_tests_properties(bench_refine.bad_input PROPERTIES LABELS bench PASS_REGULAR_EXPRESSION "--input: no input.s name contains" ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1)
add_test(NAME bench_refine.bad_strategy COMMAND bench_refine --only no-such-strategy)
set_tests_properties(bench_refine.bad_strategy PROPERTIES LABELS bench PASS_REGULAR_EXPRESSION "--only: unknown strategy" ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1)
add_test(NAME bench_refine.one_input.smoke COMMAND bench_refine --only snowglobe-distance --input box --no-tetgen)
set_tests_properties(bench_refine.one_input.smoke PROPERTIES LABELS bench ENVIRONMENT SNOWGLOBE_BENCH_SMOKE=1
  PASS_REGULAR_EXPRESSION "box, volume bound \\| snowglobe \\|" FAIL_REGULAR_EXPRESSION "cube|graded|sphere|circumcenter|NOT met")
