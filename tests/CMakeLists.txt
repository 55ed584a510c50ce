find_package(GTest REQUIRED)
include(GoogleTest)

function(snowglobe_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE snowglobe_test_support snowglobe::snowglobe GTest::gtest_main)
  snowglobe_set_warnings(${name})
  snowglobe_strict_fp(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

snowglobe_add_test(test_predicates predicates/test_predicates.cpp predicates/test_perturbation.cpp)
snowglobe_add_test(test_core core/test_delaunay.cpp core/test_point_io.cpp)
snowglobe_add_test(test_solver solver/test_number.cpp solver/test_root_isolation.cpp solver/test_kkt_enumerator.cpp
  solver/test_problem_io.cpp solver/test_torus.cpp solver/test_multivariate.cpp solver/test_box_bound.cpp)
target_include_directories(test_solver PRIVATE ${PROJECT_SOURCE_DIR}/solver/src)  # the box bound's internal header
snowglobe_add_test(test_refine refine/test_quality.cpp refine/test_refiner.cpp refine/test_boundary_geometry.cpp
  refine/test_engine_containers.cpp)
target_include_directories(test_refine PRIVATE ${PROJECT_SOURCE_DIR}/refine/src)  # the exact boundary tests' and the queue's headers

# Outside oracles for root isolation (issue 4): FLINT's real-root count and Arb's
# certified complex roots, test-only, built when Debian's libflint-dev and
# libflint-arb-dev are installed (.ci/install-deps installs them).
find_path(ARB_INCLUDE_DIR arb_fmpz_poly.h)
find_library(FLINT_LIBRARY flint)
find_library(ARB_LIBRARY NAMES flint-arb arb)
if(ARB_INCLUDE_DIR AND FLINT_LIBRARY AND ARB_LIBRARY)
  snowglobe_add_test(test_solver_oracles solver/test_root_isolation_flint.cpp)
  target_include_directories(test_solver_oracles PRIVATE ${ARB_INCLUDE_DIR})
  target_link_libraries(test_solver_oracles PRIVATE ${ARB_LIBRARY} ${FLINT_LIBRARY})
else()
  message(STATUS "FLINT/Arb not found: the outside root-isolation oracles are not built")
endif()

# The command line, end to end: the main jobs on the bundled examples, and bad input
# giving a message that names the line and a non-zero exit.
if(TARGET snowglobe_cli)
add_test(NAME cli.delaunay COMMAND snowglobe_cli delaunay ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --check)
set_tests_properties(cli.delaunay PROPERTIES PASS_REGULAR_EXPRESSION "check       valid" LABELS cli)
add_test(NAME cli.mesh_help COMMAND snowglobe_cli mesh --help)
# The usage alone: "snowglobe: unknown option" before it (exit 2) was the old answer.
set_tests_properties(cli.mesh_help PROPERTIES PASS_REGULAR_EXPRESSION "mesh POINTS \\[--strategy NAME\\]"
                     FAIL_REGULAR_EXPRESSION "snowglobe: " LABELS cli)
add_test(NAME cli.version COMMAND snowglobe_cli --version)
set_tests_properties(cli.version PROPERTIES PASS_REGULAR_EXPRESSION "^snowglobe ${PROJECT_VERSION}" LABELS cli)
add_test(NAME cli.solve COMMAND snowglobe_cli solve ${PROJECT_SOURCE_DIR}/examples/problems/snow_globe.txt)
set_tests_properties(cli.solve PROPERTIES PASS_REGULAR_EXPRESSION "status      optimal" LABELS cli)
# --tight: the exact rebuild's enclosure agrees to 15 digits.
add_test(NAME cli.solve_tight COMMAND snowglobe_cli solve ${PROJECT_SOURCE_DIR}/examples/problems/snow_globe.txt --tight)
set_tests_properties(cli.solve_tight PROPERTIES PASS_REGULAR_EXPRESSION "value       \\[0\\.82296936901024[0-9]*, 0\\.82296936901024" LABELS cli)
add_test(NAME cli.solve_bad_input COMMAND snowglobe_cli solve ${PROJECT_SOURCE_DIR}/examples/problems/bad.txt)
set_tests_properties(cli.solve_bad_input PROPERTIES WILL_FAIL TRUE LABELS cli)
add_test(NAME cli.delaunay_missing_file COMMAND snowglobe_cli delaunay /nonexistent.xyz)
set_tests_properties(cli.delaunay_missing_file PROPERTIES WILL_FAIL TRUE LABELS cli)
endif()
if(TARGET snowglobe_cli)
add_test(NAME cli.mesh COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --strategy liteng --rho 1.4 --check)
set_tests_properties(cli.mesh PROPERTIES PASS_REGULAR_EXPRESSION "bounds      met" LABELS cli)
add_test(NAME cli.mesh_log COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --strategy circumcenter
  --log ${CMAKE_CURRENT_BINARY_DIR}/cli_mesh_log.csv -o ${CMAKE_CURRENT_BINARY_DIR}/cli_mesh)
set_tests_properties(cli.mesh_log PROPERTIES
  PASS_REGULAR_EXPRESSION "wrote       .*cli_mesh_log.csv \\([0-9]+ events\\)\nwrote       .*cli_mesh.node, .*cli_mesh.ele, .*cli_mesh.face" LABELS cli)
# "met" for a circumcentre strategy bounds rho only: the line says so beside the slivers.
add_test(NAME cli.mesh_circumcenter_slivers COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --strategy circumcenter)
set_tests_properties(cli.mesh_circumcenter_slivers PROPERTIES
  PASS_REGULAR_EXPRESSION "bounds      met: 0 tets with rho >= 1.4 \\(circumcenter does not remove slivers: [1-9][0-9]* with sigma < 0.02\\)" LABELS cli)
add_test(NAME cli.mesh_close_picking_region COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --gamma 0.1 --delta 1)
set_tests_properties(cli.mesh_close_picking_region PROPERTIES
  PASS_REGULAR_EXPRESSION "gamma 0.1 and delta 1 keep the picking region's points only 0.1 times the shortest edge" LABELS cli)
# A tet domain with a 45-degree dihedral angle: refined to a volume bound it used to split
# its two facets at that edge without end; its sharp segments are protected now.
add_test(NAME cli.mesh_sharp_segments COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/wedge45.xyz --max-volume 1e-4 --check)
set_tests_properties(cli.mesh_sharp_segments PROPERTIES
  PASS_REGULAR_EXPRESSION "and 2 sharp segments \\(facets under 60 degrees\\) protected.*bounds      NOT met: [0-9]+ tets with rho >= 1.4, [0-9]+ with sigma < 0.02, [0-9]+ with volume > 0.0001.*check       valid" LABELS cli)
# A needle 1e-6 long and 1e-8 thick at 5e5 from the origin (170 ulps across): its
# segments, a rounding error apart, split each other down to neighbouring doubles
# without the size floor, and the duplicates refinement met were printed as input
# lines from past the input's end.
add_test(NAME cli.mesh_needle COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/needle.xyz --check)
set_tests_properties(cli.mesh_needle PROPERTIES
  PASS_REGULAR_EXPRESSION "size floor  [0-9]+ poor tets .* left as they are, and [1-9][0-9]* boundary splits refused.*check       valid"
  FAIL_REGULAR_EXPRESSION "duplicates" TIMEOUT 60 LABELS cli)
# A unit 4 x 4 x 4 grid jittered by up to 1e-6, scaled by 7.3. At the default tolerance
# 29 pairs of its facets meet nearly flat. The note used to name the tolerance that merges
# the flattest pair only (1e-7), which left 24 pairs apart; before that it named 1e-12 at
# 1e-7, a tolerance smaller than the one given. Then it named 1e-6, the power of ten above
# what merges the pairs found, which leaves two pairs apart (the merged facets are larger:
# see below); another grid kept three at 1e-6 and refined into the budget. It now names
# the tolerance it tried and found to merge them all: 1e-5, 6 facets and 14 Steiner
# points. (A ';' in a CMake string splits it into two expressions, either of which
# passes: '.' stands in for it.)
add_test(NAME cli.mesh_fold_suggestion COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid.xyz
  --max-steiner 50)
set_tests_properties(cli.mesh_fold_suggestion PROPERTIES
  PASS_REGULAR_EXPRESSION "note        29 pairs of facets meet within 0.0057 degrees of flat \\(the flattest at [0-9.e+-]+\\). if that is rounding, --coplanar-tolerance 1e-05 merges them"
  LABELS cli)
# A unit 4 x 4 x 4 grid, every coordinate jittered by up to 1e-6 (seed 5). At 1e-6, the
# tolerance the note used to name, 3 pairs of facets still meet nearly flat and boundary
# splitting runs into the budget (100,000 splits in 9 s); at 1e-5 the cube needs 17.
add_test(NAME cli.mesh_fold_suggestion_tried COMMAND snowglobe_cli mesh
  ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid_runaway.xyz --max-steiner 50)
set_tests_properties(cli.mesh_fold_suggestion_tried PROPERTIES
  PASS_REGULAR_EXPRESSION "--coplanar-tolerance 1e-05 merges them" LABELS cli)
add_test(NAME cli.mesh_fold_suggestion_tried_ends COMMAND snowglobe_cli mesh
  ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid_runaway.xyz --coplanar-tolerance 1e-5 --check)
set_tests_properties(cli.mesh_fold_suggestion_tried_ends PROPERTIES
  PASS_REGULAR_EXPRESSION "convex hull domain: 6 facets.*bounds      met.*check       valid"
  FAIL_REGULAR_EXPRESSION "note  " TIMEOUT 60 LABELS cli)
add_test(NAME cli.mesh_fold_merged COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid.xyz
  --coplanar-tolerance 1e-6 --check)
set_tests_properties(cli.mesh_fold_merged PROPERTIES
  PASS_REGULAR_EXPRESSION "convex hull domain: 8 facets.*bounds      met.*check       valid" TIMEOUT 60 LABELS cli)
# A 3 x 3 x 3 grid jittered by 1e-6 of its side (1,000, at -5e5; fuzzing, 2026-12-23). At
# 1e-5 its hull is the cube's 6 faces, but a sliver hull triangle of nearly collinear
# points along an edge, taken in by one face, lay nearly in the next face's plane: the
# note said two facets met 4e-5 degrees from flat and that a tolerance of 1 would merge
# them. The default tolerance's note names 1e-5 (1e-6 lets refinement end too).
add_test(NAME cli.mesh_fold_faces_at_right_angles COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid_far.xyz
  --coplanar-tolerance 1e-5 --check)
set_tests_properties(cli.mesh_fold_faces_at_right_angles PROPERTIES
  PASS_REGULAR_EXPRESSION "convex hull domain: 6 facets.*bounds      met.*check       valid"
  FAIL_REGULAR_EXPRESSION "note  " TIMEOUT 60 LABELS cli)
add_test(NAME cli.mesh_fold_far_suggestion COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid_far.xyz
  --max-steiner 50)
set_tests_properties(cli.mesh_fold_far_suggestion PROPERTIES
  PASS_REGULAR_EXPRESSION "--coplanar-tolerance 1e-05 merges them" LABELS cli)
add_test(NAME cli.mesh_fold_far_merged COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/jittered_grid_far.xyz
  --coplanar-tolerance 1e-6 --check)
set_tests_properties(cli.mesh_fold_far_merged PROPERTIES
  PASS_REGULAR_EXPRESSION "bounds      met.*check       valid" TIMEOUT 60 LABELS cli)
# A 1e-3 box at 5e5 from the origin (31 points; fuzzing, 2026-12-24): an ulp there is
# 5.8e-11, more than the default tolerance of its diagonal, and rounding folds two faces
# by about one. Taken apart, the near-flat facets left cracks in the mesh written; the
# tolerance is raised to the coordinates' precision, and the summary says so.
add_test(NAME cli.mesh_tolerance_raised_to_the_precision COMMAND snowglobe_cli mesh
  ${CMAKE_CURRENT_SOURCE_DIR}/data/small_box_far.xyz --strategy snowglobe-angle --rho 2 --check)
set_tests_properties(cli.mesh_tolerance_raised_to_the_precision PROPERTIES
  PASS_REGULAR_EXPRESSION "convex hull domain: 6 facets, 12 segments \\(grown from 10 exactly planar pieces within the coplanarity tolerance [0-9.e+-]+, raised from 1e-08 to 16 ulps of the largest coordinate\\).*bounds      met.*check       valid"
  FAIL_REGULAR_EXPRESSION "note  " TIMEOUT 60 LABELS cli)
# 20 random points in a 6.8 x 6.7 x 7e-5 slab (fuzzing): the facets of its top (and of
# its bottom) meet nearly flat because the slab is thin, and a tolerance that merged them
# would flatten the hull (refinement then stops on a flat hull): the note says so
# instead of suggesting one. Where a top facet meets a bottom one the hull is a knife
# edge, not flat: 15 pairs, not 18.
add_test(NAME cli.mesh_fold_thin_slab COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/thin_slab.xyz
  --max-steiner 50)
set_tests_properties(cli.mesh_fold_thin_slab PROPERTIES
  PASS_REGULAR_EXPRESSION "note        15 pairs of facets meet within 0.0057 degrees of flat \\(the flattest at [0-9.e+-]+\\). the hull is only [0-9.e+-]+ of its diagonal thick across them: a thin domain's, not rounding"
  FAIL_REGULAR_EXPRESSION "merges them" LABELS cli)
# Two clusters of 8 points 1,000 apart (fuzzing, 2026-12-23). Without the boundary's
# constraints the placement's member search went through the flat boundary tets, whose
# circumballs take exact arithmetic and meet everything: 1,000 insertions took 10.7 s and
# 3,000 took 99 s. Now all 3,700 take 0.3 s (the timeout guards against the old
# behaviour; it is no speed target).
add_test(NAME cli.mesh_no_boundary_constraints_flat_tets COMMAND snowglobe_cli mesh
  ${CMAKE_CURRENT_SOURCE_DIR}/data/two_clusters.xyz --no-boundary-constraints --check)
set_tests_properties(cli.mesh_no_boundary_constraints_flat_tets PROPERTIES
  PASS_REGULAR_EXPRESSION "check       valid" TIMEOUT 60 LABELS cli)
add_test(NAME cli.mesh_min_dihedral COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --min-dihedral 10 --check)
set_tests_properties(cli.mesh_min_dihedral PROPERTIES
  PASS_REGULAR_EXPRESSION "dihedral    [1-9][0-9]* of the tets processed were poor only by the 10-degree bound \\(--dihedral-retries 3.*bounds      met: 0 tets with rho >= 1.4, 0 with sigma < 0.02, 0 with a dihedral angle < 10 deg" LABELS cli)
add_test(NAME cli.mesh_dihedral_retries COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz
  --min-dihedral 10 --dihedral-retries 3 --check)
set_tests_properties(cli.mesh_dihedral_retries PROPERTIES
  PASS_REGULAR_EXPRESSION "dihedral    [0-9]+ of the tets processed were poor only by the 10-degree bound; [1-9][0-9]* placements would have made one, [1-9][0-9]* of them moved clear.*bounds      met: 0 tets with rho >= 1.4, 0 with sigma < 0.02, 0 with a dihedral angle < 10 deg.*check       valid" LABELS cli)
add_test(NAME cli.mesh_bad_dihedral_retries COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz
  --min-dihedral 10 --dihedral-retries 17)
set_tests_properties(cli.mesh_bad_dihedral_retries PROPERTIES
  PASS_REGULAR_EXPRESSION "dihedral_retries must be in \\[0, 16\\]" LABELS cli)
add_test(NAME cli.mesh_bad_dihedral COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --min-dihedral 80)
set_tests_properties(cli.mesh_bad_dihedral PROPERTIES WILL_FAIL TRUE LABELS cli)
# A 1 x 1 x 0.02 box (and 100 points) rotated about two axes: its faces are a rounding
# error from planar, and only the coplanarity tolerance makes them six facets again.
add_test(NAME cli.mesh_rotated_thin_box COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/thin_box_rotated.xyz --check)
set_tests_properties(cli.mesh_rotated_thin_box PROPERTIES
  PASS_REGULAR_EXPRESSION "6 facets, 12 segments \\(grown from 11 exactly planar pieces.*bounds      met.*check       valid" LABELS cli)
add_test(NAME cli.mesh_bad_coplanar_tolerance COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --coplanar-tolerance -1)
set_tests_properties(cli.mesh_bad_coplanar_tolerance PROPERTIES WILL_FAIL TRUE LABELS cli)
# A mistyped output directory is reported before refining (no 'steiner' line), not after.
add_test(NAME cli.mesh_bad_output_directory COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz
  -o /nonexistent/dir/mesh)
set_tests_properties(cli.mesh_bad_output_directory PROPERTIES
  PASS_REGULAR_EXPRESSION "error: -o /nonexistent/dir/mesh: directory '/nonexistent/dir' does not exist"
  FAIL_REGULAR_EXPRESSION "steiner" LABELS cli)
# A hull flat within the coplanarity tolerance is an input error (exit 1, no usage), not
# an empty mesh that meets every bound.
add_test(NAME cli.mesh_flat_hull COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/flat_slab.xyz)
set_tests_properties(cli.mesh_flat_hull PROPERTIES
  PASS_REGULAR_EXPRESSION "error: .*flat_slab.xyz: refine: the convex hull is flat within the coplanarity tolerance 1e-08"
  FAIL_REGULAR_EXPRESSION "usage:|bounds" LABELS cli)
# Counts and seeds are whole numbers: a negative or huge one was cast from a double
# (undefined behaviour; --max-steiner 1e30 became a budget of 0).
add_test(NAME cli.mesh_bad_seed COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --seed -1)
set_tests_properties(cli.mesh_bad_seed PROPERTIES PASS_REGULAR_EXPRESSION "--seed needs a whole number >= 0 below 2\\^64, not '-1'"
                     FAIL_REGULAR_EXPRESSION "steiner     [0-9]" LABELS cli)
add_test(NAME cli.mesh_huge_budget COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --rho 2 --max-steiner 1e30)
set_tests_properties(cli.mesh_huge_budget PROPERTIES PASS_REGULAR_EXPRESSION "bounds      met" LABELS cli)
add_test(NAME cli.mesh_bad_strategy COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --strategy bogus)
set_tests_properties(cli.mesh_bad_strategy PROPERTIES WILL_FAIL TRUE LABELS cli)
# A repeated input point is merged, and the summary names its line and the line it repeats.
add_test(NAME cli.mesh_duplicate COMMAND snowglobe_cli mesh ${CMAKE_CURRENT_SOURCE_DIR}/data/duplicate.xyz --check)
set_tests_properties(cli.mesh_duplicate PROPERTIES
  PASS_REGULAR_EXPRESSION "duplicates  1 input point equal to an earlier one[^\n]*duplicate.xyz:6 repeats line 2" LABELS cli)
add_test(NAME cli.mesh_bad_number COMMAND snowglobe_cli mesh ${PROJECT_SOURCE_DIR}/examples/data/cube1000.xyz --rho 1.4x)
set_tests_properties(cli.mesh_bad_number PROPERTIES WILL_FAIL TRUE LABELS cli)
endif()
