cmake_minimum_required(VERSION 3.25)
project(snowglobe VERSION 0.1.0
  DESCRIPTION "Exact-predicate 3D Delaunay triangulation and snow-globe mesh refinement"
  LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# ISO mode: GNU mode would let GCC contract a*b+c into an FMA (-ffp-contract=fast),
# which silently voids the predicates' error bounds.
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(SNOWGLOBE_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(SNOWGLOBE_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(SNOWGLOBE_BUILD_APPS "Build the snowglobe command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(SNOWGLOBE_WERROR "Treat warnings as errors (CI)" OFF)
option(SNOWGLOBE_NATIVE "Compile for this machine (-march=native: hardware FMA in the exact stages)" OFF)
option(SNOWGLOBE_WITH_CGAL "Build CGAL side-by-side benchmarks when CGAL is found" ON)

if(SNOWGLOBE_NATIVE AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-march=native)
endif()

include(GNUInstallDirs)
include(SnowglobeModule)

add_subdirectory(predicates)
add_subdirectory(core)
add_subdirectory(solver)
add_subdirectory(refine)

# The umbrella target: what a consumer links to get every module.
add_library(snowglobe INTERFACE)
add_library(snowglobe::snowglobe ALIAS snowglobe)
target_link_libraries(snowglobe INTERFACE ${SNOWGLOBE_MODULES})
install(TARGETS snowglobe EXPORT snowglobeTargets)

if(SNOWGLOBE_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(SNOWGLOBE_BUILD_TESTS OR SNOWGLOBE_BUILD_BENCHMARKS)
  add_subdirectory(tests/support)  # exact oracles: tests and benchmarks compare with them
endif()
if(SNOWGLOBE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SNOWGLOBE_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(bench)
endif()

include(SnowglobePackage)
