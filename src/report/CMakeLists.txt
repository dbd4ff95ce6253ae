metrobot_add_module(report
  SOURCES svg.cpp html.cpp surface.cpp scan_mesh_view.cpp
  PUBLIC_DEPS metrobot_core
  PRIVATE_DEPS fmt::fmt)
