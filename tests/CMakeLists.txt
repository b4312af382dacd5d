# The test suite mirrors the source folders. ctest runs two tests at a time
# (the presets' jobs = 2) and the cores are never oversubscribed: a test runs
# on one thread, beside another, unless its name contains "Thread". Those set
# their own thread counts (1, 2, 3) and compare the bits; they run alone, on
# both cores (PROCESSORS 2), since OpenMP's spinning barriers make small-grid
# tests many times slower when more threads than cores spin. The timeouts (the
# presets' 1200 s, and those below) are far above the tests' times: they catch
# a hang, not a slow machine.
include(GoogleTest)

function(vpump_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE vpump_app GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE VPUMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             VPUMP_LBM_EXE="$<TARGET_FILE:vpump_lbm>" VPUMP_SPECTRAL_EXE="$<TARGET_FILE:vpump_spectral>")
  gtest_discover_tests(${name} TEST_FILTER "-*Thread*" DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1)
  gtest_discover_tests(${name} TEST_FILTER "*Thread*" DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT OMP_NUM_THREADS=2 PROCESSORS 2)
endfunction()

vpump_test(test_core core/test_config.cpp core/test_balance.cpp core/test_memory.cpp)
vpump_test(test_geometry geometry/test_tank2d.cpp geometry/test_loop3d.cpp)
vpump_test(test_ib ib/test_kernels.cpp ib/test_interaction.cpp ib/test_forces.cpp ib/test_disk.cpp)
vpump_test(test_lbm lbm/test_lattice.cpp lbm/test_units.cpp lbm/test_validation.cpp lbm/test_validation3d.cpp
           lbm/test_membrane.cpp lbm/test_fast_kernel.cpp lbm/test_needed_moments.cpp lbm/test_reference_moments.cpp)
vpump_test(test_output output/test_output.cpp output/test_pvti.cpp output/test_vortex.cpp output/test_checkpoint.cpp)
vpump_test(test_analysis analysis/test_loops.cpp)
target_link_libraries(test_analysis PRIVATE vpump::analysis)
vpump_test(test_spectral spectral/test_spectral.cpp)
vpump_test(test_apps apps/test_bad_input.cpp apps/test_run.cpp apps/test_sections.cpp apps/test_mpi_fields.cpp)
target_compile_definitions(test_apps PRIVATE VPUMP_MPIEXEC="${MPIEXEC_EXECUTABLE}")
target_link_libraries(test_output PRIVATE ${VTK_LIBRARIES} PkgConfig::HDF5)
target_link_libraries(test_apps PRIVATE ${VTK_LIBRARIES})
add_dependencies(test_apps vpump_lbm vpump_spectral)

add_test(NAME vpump_compare.short_case
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_compare.py
                 ${PROJECT_BINARY_DIR}/apps/vpump_compare ${PROJECT_SOURCE_DIR}/apps/tank2d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_compare)
set_tests_properties(vpump_compare.short_case PROPERTIES ENVIRONMENT OMP_NUM_THREADS=2 PROCESSORS 2 TIMEOUT 900)
add_test(NAME vpump_sweep.tiny_sweep
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_sweep.py
                 ${PROJECT_BINARY_DIR}/apps/vpump_sweep ${PROJECT_SOURCE_DIR}/apps/tank2d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_sweep)
# Two jobs at once: both cores.
set_tests_properties(vpump_sweep.tiny_sweep PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 PROCESSORS 2 TIMEOUT 900)
# Against a real single-node Slurm that the test starts (slurm_cluster.py: munged, slurmctld and slurmd from
# scripts/install-deps) and stops; its array tasks run two cases at once: both cores.
add_test(NAME vpump_sweep.slurm_array
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_sweep_slurm.py
                 ${PROJECT_BINARY_DIR}/apps/vpump_sweep ${PROJECT_SOURCE_DIR}/apps/tank2d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_sweep_slurm)
set_tests_properties(vpump_sweep.slurm_array PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 PROCESSORS 2 TIMEOUT 900)
add_test(NAME validation_runs.resume_and_archive
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_validation_runs.py
                 ${PROJECT_SOURCE_DIR}/scripts/validation-runs ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/docs/data
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_validation_runs)
set_tests_properties(validation_runs.resume_and_archive PROPERTIES TIMEOUT 600)
# Two cases at once, one thread each: both cores.
add_test(NAME tank2d.grid_convergence
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_convergence.py
                 $<TARGET_FILE:vpump_lbm> $<TARGET_FILE:vpump_spectral> ${PROJECT_SOURCE_DIR}/apps/tank2d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_convergence)
set_tests_properties(tank2d.grid_convergence PROPERTIES PROCESSORS 2 TIMEOUT 900)
add_test(NAME claim_count.known_cases
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_claim.py
                 ${PROJECT_SOURCE_DIR}/scripts/claim-count ${CMAKE_CURRENT_BINARY_DIR}/scratch_claim)
set_tests_properties(claim_count.known_cases PROPERTIES TIMEOUT 300)
add_test(NAME vpump_bench.quick_json
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_bench.py $<TARGET_FILE:vpump_bench>)
# It measures the scaling from 1 to 2 threads: alone, on both cores.
set_tests_properties(vpump_bench.quick_json PROPERTIES ENVIRONMENT OMP_NUM_THREADS=2 PROCESSORS 2 TIMEOUT 900)
add_test(NAME vpump_lbm.stops_cleanly_on_a_signal
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_signal.py $<TARGET_FILE:vpump_lbm>
                 $<TARGET_FILE:vpump_spectral> ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${CMAKE_CURRENT_BINARY_DIR}/scratch_signal)
set_tests_properties(vpump_lbm.stops_cleanly_on_a_signal PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 TIMEOUT 900)
add_test(NAME vpump_lbm.restart_is_bitwise_exact
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_restart.py $<TARGET_FILE:vpump_lbm>
                 $<TARGET_FILE:vpump_spectral> ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${PROJECT_SOURCE_DIR}/apps/loop3d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_restart)
set_tests_properties(vpump_lbm.restart_is_bitwise_exact PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 TIMEOUT 1500)
add_test(NAME vpump_lbm.restart_extends_a_run
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_extend.py $<TARGET_FILE:vpump_lbm>
                 $<TARGET_FILE:vpump_spectral> ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${PROJECT_SOURCE_DIR}/apps/loop3d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_extend)
set_tests_properties(vpump_lbm.restart_extends_a_run PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 TIMEOUT 1500)

# The fuzz target of the INI and --set parsing (libFuzzer needs clang, which
# scripts/install-deps installs). Built with clang beside the GCC build: it
# compiles only core/config.cpp and apps/schema.cpp, which use nothing but the
# C library inih and fmt. The test is bounded by a run count and a per-input
# timeout (a hang is a failure), and starts from the corpus in tests/fuzz/corpus.
find_program(VPUMP_CLANGXX NAMES clang++-14 clang++)
if(VPUMP_CLANGXX)
  set(fuzz_exe ${CMAKE_CURRENT_BINARY_DIR}/fuzz_config_parsing)
  set(fuzz_sources ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_config.cpp ${PROJECT_SOURCE_DIR}/core/config.cpp
                   ${PROJECT_SOURCE_DIR}/apps/schema.cpp)
  add_custom_command(OUTPUT ${fuzz_exe}
                     COMMAND ${VPUMP_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined
                             -fno-sanitize-recover=undefined -I${PROJECT_SOURCE_DIR} ${fuzz_sources} -linih -lfmt
                             -o ${fuzz_exe}
                     DEPENDS ${fuzz_sources} ${PROJECT_SOURCE_DIR}/core/config.hpp ${PROJECT_SOURCE_DIR}/apps/schema.hpp
                     COMMENT "Building the libFuzzer target fuzz_config with clang" VERBATIM)
  add_custom_target(vpump_fuzz_config ALL DEPENDS ${fuzz_exe})
  # A fresh output corpus each run (libFuzzer writes new inputs into the first
  # folder); at most 20000 inputs or 120 s, whichever comes first.
  set(fuzz_out ${CMAKE_CURRENT_BINARY_DIR}/fuzz_corpus)
  add_test(NAME fuzz.config_and_set_parsing
           COMMAND sh -c "rm -rf '${fuzz_out}' && mkdir -p '${fuzz_out}' && exec '${fuzz_exe}' -runs=20000 -max_total_time=120 -timeout=5 -max_len=4096 -seed=1 -print_final_stats=1 '${fuzz_out}' '${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus'")
  set_tests_properties(fuzz.config_and_set_parsing PROPERTIES TIMEOUT 900)
else()
  message(WARNING "clang++ not found: the fuzz test of the INI parsing is not built (scripts/install-deps installs it)")
endif()

# docs/configuration.md holds the output of --list-keys, the schema's own table.
add_test(NAME docs.configuration_matches_the_schema
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_list_keys.py $<TARGET_FILE:vpump_lbm>
                 ${PROJECT_SOURCE_DIR}/docs/configuration.md)
set_tests_properties(docs.configuration_matches_the_schema PROPERTIES TIMEOUT 60)

# The parts of the distributed lattice against the whole grid, under mpirun
# on 2 and 3 ranks (its own main: MPI_Init, one report from rank 0).
add_executable(test_mpi mpi/test_slabs.cpp)
target_link_libraries(test_mpi PRIVATE vpump::lbm vpump::ib GTest::gtest MPI::MPI_CXX vpump_warnings)
foreach(ranks 2 3)
  add_test(NAME mpi.slab_parts_on_${ranks}_ranks
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} ${MPIEXEC_PREFLAGS} --oversubscribe
                   --allow-run-as-root -q $<TARGET_FILE:test_mpi>)
  set_tests_properties(mpi.slab_parts_on_${ranks}_ranks PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 PROCESSORS 2 TIMEOUT 300)
endforeach()

add_test(NAME mpi.bench_ranks
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_bench_ranks.py ${MPIEXEC_EXECUTABLE}
                 ${MPIEXEC_NUMPROC_FLAG} $<TARGET_FILE:vpump_bench> ${MPIEXEC_PREFLAGS} --oversubscribe
                 --allow-run-as-root -q)
set_tests_properties(mpi.bench_ranks PROPERTIES PROCESSORS 2 TIMEOUT 300)

# The programs under an MPI launcher (FindMPI's mpiexec; CI runs as root, and
# two ranks on a 2-core machine may need more slots than cores).
add_test(NAME mpi.programs_under_a_launcher
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_mpi_ranks.py ${MPIEXEC_EXECUTABLE}
                 ${MPIEXEC_NUMPROC_FLAG} $<TARGET_FILE:vpump_lbm> $<TARGET_FILE:vpump_spectral>
                 ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${CMAKE_CURRENT_BINARY_DIR}/scratch_mpi
                 ${MPIEXEC_PREFLAGS} --oversubscribe --allow-run-as-root -q)
set_tests_properties(mpi.programs_under_a_launcher PROPERTIES PROCESSORS 2 TIMEOUT 600)

# vpump_lbm's slabs give the one-process run's bits (scripts/runs-equal), on any
# rank count, across restarts on other rank counts, after a rank is killed and
# after SIGTERM. Each script bounds every launch with a timeout; OMP_NUM_THREADS=1
# per rank unless a launch asks for two threads.
set(vpump_mpi_launch ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} $<TARGET_FILE:vpump_lbm>
    ${PROJECT_SOURCE_DIR}/scripts/runs-equal)
set(vpump_mpi_flags ${MPIEXEC_PREFLAGS} --oversubscribe --allow-run-as-root -q)
add_test(NAME mpi.same_bits_on_any_rank_count
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_mpi_same_bits.py ${vpump_mpi_launch}
                 ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${PROJECT_SOURCE_DIR}/apps/loop3d.ini
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_mpi_same_bits ${vpump_mpi_flags})
add_test(NAME mpi.restart_on_other_rank_counts
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_mpi_restart.py ${vpump_mpi_launch}
                 ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${CMAKE_CURRENT_BINARY_DIR}/scratch_mpi_restart ${vpump_mpi_flags})
add_test(NAME mpi.rank_killed
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_mpi_rank_killed.py ${vpump_mpi_launch}
                 ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${CMAKE_CURRENT_BINARY_DIR}/scratch_mpi_rank_killed
                 ${vpump_mpi_flags})
add_test(NAME mpi.stopped_by_sigterm
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/apps/test_mpi_sigterm.py ${vpump_mpi_launch}
                 ${PROJECT_SOURCE_DIR}/apps/tank2d.ini ${CMAKE_CURRENT_BINARY_DIR}/scratch_mpi_sigterm ${vpump_mpi_flags})
set_tests_properties(mpi.same_bits_on_any_rank_count mpi.restart_on_other_rank_counts mpi.rank_killed
                     mpi.stopped_by_sigterm PROPERTIES ENVIRONMENT OMP_NUM_THREADS=1 PROCESSORS 2 TIMEOUT 300)
# The tables of docs/validation.md against scripts/validation-tables' output from docs/data.
add_test(NAME docs.validation_tables
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_validation_tables.py
                 ${PROJECT_SOURCE_DIR}/scripts/validation-tables ${PROJECT_SOURCE_DIR}/docs/validation.md
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch_validation_tables)
set_tests_properties(docs.validation_tables PROPERTIES TIMEOUT 300)
