snowglobe_add_module(NAME core
  SOURCES src/tet_mesh.cpp src/spatial_sort.cpp src/delaunay.cpp src/removal.cpp src/validity.cpp
          src/point_io.cpp
  DEPS snowglobe::predicates)
