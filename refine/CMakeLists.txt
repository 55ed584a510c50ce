snowglobe_add_module(NAME refine
  SOURCES src/quality.cpp src/construction.cpp src/boundary_geometry.cpp src/strategies.cpp src/refiner.cpp src/domain.cpp
  DEPS snowglobe::core snowglobe::solver)
