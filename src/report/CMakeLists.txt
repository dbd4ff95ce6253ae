metrobot_add_module(report
  SOURCES svg.cpp
  PUBLIC_DEPS metrobot_core
  PRIVATE_DEPS fmt::fmt)
