find_package(GMP REQUIRED)
find_package(MPFR REQUIRED)
find_package(Boost 1.74 REQUIRED)
snowglobe_add_module(NAME solver
  SOURCES src/number.cpp src/polynomial.cpp src/root_isolation.cpp src/problem.cpp src/problem_io.cpp src/kkt_enumerator.cpp src/branch_and_bound.cpp src/box_bound.cpp src/multivariate.cpp
  DEPS Boost::headers MPFR::MPFR GMP::GMP
  PRIVATE_DEPS snowglobe::predicates)
