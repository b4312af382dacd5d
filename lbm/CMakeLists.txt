# vpump::lbm: D2Q9 / D3Q19 lattice-Boltzmann fluid with Guo forcing and the one
# unit converter. Knows the grid and field types of core, never the structures.
add_library(vpump_lbm_fluid units.cpp fluid.cpp)
add_library(vpump::lbm ALIAS vpump_lbm_fluid)
target_link_libraries(vpump_lbm_fluid PUBLIC vpump::core OpenMP::OpenMP_CXX PRIVATE fmt::fmt vpump_warnings)
