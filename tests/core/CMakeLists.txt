metrobot_test(test_core test_csv.cpp test_geometry.cpp test_files.cpp test_triangle_bvh.cpp test_suggest.cpp
  test_mesh_io.cpp test_strings.cpp)
