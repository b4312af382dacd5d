# vpump::ib: delta kernels, spreading and interpolation, the structure forces
# and the section diagnostics. Knows the geometry and the grid-field types of
# core, never a fluid's internals.
add_library(vpump_ib kernels.cpp forces.cpp force_kernels.cpp section.cpp)
# StructureForces reproduces the plain loops' roundings: neither file is
# contracted into fused multiply-adds, so that both round every operation alike.
# No errno from sqrt (its argument is a sum of squares), so that it vectorises.
set_source_files_properties(forces.cpp force_kernels.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-fno-math-errno")
add_library(vpump::ib ALIAS vpump_ib)
target_link_libraries(vpump_ib PUBLIC vpump::geometry vpump::core OpenMP::OpenMP_CXX PRIVATE fmt::fmt vpump_warnings)
