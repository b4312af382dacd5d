# vpump::spectral: Peskin's FFT-based fluid on a periodic MAC grid, the
# reference the LBM is checked against. Knows core's grid types, never the structures.
add_library(vpump_spectral_fluid fluid.cpp)
add_library(vpump::spectral ALIAS vpump_spectral_fluid)
target_link_libraries(vpump_spectral_fluid PUBLIC vpump::core OpenMP::OpenMP_CXX PRIVATE ${FFTW_OMP_LIBRARY} PkgConfig::FFTW fmt::fmt vpump_warnings)
