snowglobe_add_module(NAME refine
  SOURCES src/quality.cpp
  DEPS snowglobe::core snowglobe::solver)
