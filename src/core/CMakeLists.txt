metrobot_add_module(core
  SOURCES error.cpp config_archive.cpp config_json.cpp csv.cpp files.cpp geometry.cpp yaml_util.cpp progress.cpp triangle_bvh.cpp suggest.cpp hash.cpp
          strings.cpp mpi.cpp robust_loss.cpp mesh.cpp mesh_io.cpp mesh_ply.cpp mesh_gmsh_medit.cpp
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt yaml-cpp
  PRIVATE_DEPS spdlog::spdlog OpenSSL::Crypto MPI::MPI_CXX)
