# The core module's own tests: they link metrobot::core only.
metrobot_test(test_core MODULE metrobot::core LABEL unit SOURCES test_csv.cpp test_geometry.cpp test_files.cpp
  test_triangle_bvh.cpp test_suggest.cpp test_config_archive.cpp test_gmres.cpp test_mesh_io.cpp test_strings.cpp
  test_error.cpp test_config_json.cpp test_parallel.cpp test_mpi_share.cpp)
