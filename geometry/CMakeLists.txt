# vpump::geometry: the solver-independent Lagrangian description of a model:
# points, fibers with rest lengths, tethers and targets, measures, the pump
# drive and the measurement sections. Depends on nothing numerical.
add_library(vpump_geometry structure.cpp pump.cpp tank2d.cpp loop3d.cpp)
add_library(vpump::geometry ALIAS vpump_geometry)
target_link_libraries(vpump_geometry PUBLIC vpump::core Eigen3::Eigen PRIVATE OpenMP::OpenMP_CXX fmt::fmt vpump_warnings)
