snowglobe_add_module(NAME predicates
  SOURCES src/expansion.cpp src/orient.cpp src/insphere.cpp src/perturbation.cpp src/range.cpp src/stats.cpp)
