# vpump::ib: delta kernels, spreading and interpolation, the structure forces
# and the section diagnostics. Knows the geometry and the grid-field types of
# core, never a fluid's internals.
add_library(vpump_ib kernels.cpp forces.cpp section.cpp)
add_library(vpump::ib ALIAS vpump_ib)
target_link_libraries(vpump_ib PUBLIC vpump::geometry vpump::core OpenMP::OpenMP_CXX PRIVATE fmt::fmt vpump_warnings)
