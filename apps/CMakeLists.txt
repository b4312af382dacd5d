# apps: the executables and the shipped .ini files. vpump_app holds what the
# programs share (the key schema, the run folder, the coupled tank2d run).
add_library(vpump_app schema.cpp run_folder.cpp lbm_tank2d.cpp cli.cpp)
target_link_libraries(vpump_app PUBLIC vpump::geometry vpump::ib vpump::lbm vpump::output vpump::core CLI11::CLI11
                      fmt::fmt OpenMP::OpenMP_CXX PRIVATE vpump_warnings)

add_executable(vpump_lbm vpump_lbm.cpp)
target_link_libraries(vpump_lbm PRIVATE vpump_app vpump_warnings)
