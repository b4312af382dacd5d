# vpump::output: HDF5 time series, VTK XML fields and markers with a .pvd
# collection, and JSON summaries. Depends only on core's grid types.
add_library(vpump_output series.cpp vtk_writer.cpp summary.cpp vortex.cpp checkpoint.cpp)
add_library(vpump::output ALIAS vpump_output)
target_link_libraries(vpump_output PUBLIC vpump::core nlohmann_json::nlohmann_json Eigen3::Eigen OpenMP::OpenMP_CXX
                      PRIVATE PkgConfig::HDF5 ${VTK_LIBRARIES} fmt::fmt vpump_warnings)
