cmake_minimum_required(VERSION 3.25)
project(vpump VERSION 0.1.0 LANGUAGES C CXX)

# vpump: valveless pumping (Liebau effect) with the immersed boundary method.
# One folder, one target; the dependency graph is spelled out in each folder.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VPUMP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VPUMP_NATIVE "Compile for the host CPU (-march=native); OFF for a portable x86-64 binary" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
# Debian's OpenMPI (scripts/install-deps): the programs run as one process, or
# as the ranks of an MPI job under mpirun or srun (apps/processes.hpp).
find_package(MPI REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
# libvtk9-dev pulls in the MPI build of HDF5 beside the serial one. vpump's
# files are written by one process, so it names the serial HDF5 explicitly and
# never lets FindHDF5 pick the h5cc wrapper.
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5-serial)
pkg_check_modules(FFTW REQUIRED IMPORTED_TARGET fftw3)
# FFTW's OpenMP threads (libfftw3-dev ships the library; fftw3.pc does not name it).
find_library(FFTW_OMP_LIBRARY fftw3_omp REQUIRED HINTS ${FFTW_LIBRARY_DIRS})
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET inih)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOImage)

add_library(vpump_warnings INTERFACE)
target_compile_options(vpump_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
# -march=native goes to every target, tests included: Eigen's fixed-size types
# change their alignment with the instruction set, so objects built with and
# without it must never be linked together.
if(VPUMP_NATIVE)
  add_compile_options(-march=native)
endif()

add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(ib)
add_subdirectory(lbm)
add_subdirectory(spectral)
add_subdirectory(output)
add_subdirectory(analysis)
add_subdirectory(apps)

if(VPUMP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
