find_package(Catch2 2 REQUIRED)
include(Catch)

# the fast cases (inputs, outputs, scenes, contact laws, energy books, clumps, rotations,
# contact histories, rolling resistance, the calibration's parts): the only ones the
# sanitizer build compiles (GRANLAB_SANITIZE); the DEM-heavy lab, band, membrane,
# checkpoint and determinism cases run in the normal build
set(granlab_fast_tests
  test_main.cpp
  test_clump_mass.cpp
  test_contact_laws.cpp
  test_rotation.cpp
  test_energy_box.cpp
  test_history_rebuild.cpp
  test_scene.cpp
  test_rolling.cpp
  test_output_safety.cpp
  test_calibrate.cpp
  test_bad_input.cpp
  test_config.cpp
  test_study_stats.cpp
  test_parallel.cpp)
set(granlab_slow_tests
  test_chung_ooi.cpp
  test_determinism.cpp
  test_lab.cpp
  test_shape.cpp
  test_band.cpp
  test_analysis.cpp
  test_membrane.cpp
  test_servo.cpp
  test_checkpoint.cpp
  test_cluster.cpp
  test_study.cpp)
# ctest splits a discovered name at ';', and the pieces then match no case and "pass":
# a test name with one would silently never run
foreach(f ${granlab_fast_tests} ${granlab_slow_tests})
  file(STRINGS ${f} bad REGEX "TEST_CASE\\(\"[^\"]*;")
  if(bad)
    message(FATAL_ERROR "${f}: a TEST_CASE name holds ';', which ctest would split: ${bad}")
  endif()
endforeach()
if(GRANLAB_SANITIZE)
  add_executable(granlab_tests ${granlab_fast_tests})
else()
  add_executable(granlab_tests ${granlab_fast_tests} ${granlab_slow_tests})
endif()
target_link_libraries(granlab_tests PRIVATE granlab_app Catch2::Catch2 HDF5::HDF5)
target_compile_definitions(granlab_tests PRIVATE
  GRANLAB_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data"
  GRANLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  GRANLAB_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  GRANLAB_BINARY="$<TARGET_FILE:granlab>")
if(MPI_C_FOUND)
  target_compile_definitions(granlab_tests PRIVATE GRANLAB_TEST_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
add_dependencies(granlab_tests granlab)
# a case that hangs (a lost child, a dead rank's peers) fails instead of stalling CI
catch_discover_tests(granlab_tests PROPERTIES TIMEOUT 900)

# A minute of mutation fuzzing of the input readers (tests/fuzz/fuzz_config.py): every
# garbled scene, campaign, calibration and curve file must end in exit 0 or 2.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME "fuzzed inputs end in exit 0 or 2 (60 s of mutations)"
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_config.py $<TARGET_FILE:granlab> 60 1)
endif()
