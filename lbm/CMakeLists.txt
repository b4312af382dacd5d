# vpump::lbm: D2Q9 / D3Q19 lattice-Boltzmann fluid with Guo forcing and the one
# unit converter. Knows the grid and field types of core, never the structures.
add_library(vpump_lbm_fluid units.cpp fluid.cpp reference.cpp)
add_library(vpump::lbm ALIAS vpump_lbm_fluid)
target_link_libraries(vpump_lbm_fluid PUBLIC vpump::core OpenMP::OpenMP_CXX PRIVATE fmt::fmt vpump_warnings)
# No contraction of a * b + c into fused multiply-adds in the kernels. With
# contraction the compiler fuses the same node code differently in the AA
# pattern's even and odd sweep (and in the plain kernel), so a run's bits
# would depend on how often its layout is put back (each checkpoint does), and
# the fast kernel would match the plain one only to rounding. Without it all
# of them give the same bits, and the plain kernel (reference.cpp) computes
# each value as its expression spells it.
set_source_files_properties(fluid.cpp reference.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
