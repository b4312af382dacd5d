# apps: the executables and the shipped .ini files. vpump_app holds what the
# programs share (the key schema, the run folder, the couplings, the tank2d run).
add_library(vpump_app schema.cpp run_folder.cpp tank2d_run.cpp cli.cpp)
target_link_libraries(vpump_app PUBLIC vpump::geometry vpump::ib vpump::lbm vpump::spectral vpump::output vpump::core
                      CLI11::CLI11 fmt::fmt OpenMP::OpenMP_CXX PRIVATE vpump_warnings)

foreach(program vpump_lbm vpump_spectral)
  add_executable(${program} ${program}.cpp)
  target_link_libraries(${program} PRIVATE vpump_app vpump_warnings)
endforeach()
