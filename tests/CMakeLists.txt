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
snowglobe_add_test(test_solver solver/test_number.cpp solver/test_root_isolation.cpp)
