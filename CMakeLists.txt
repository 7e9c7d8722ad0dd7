cmake_minimum_required(VERSION 3.25)
project(granlab VERSION 0.1.0 LANGUAGES C CXX)

# granlab: a multi-sphere DEM engine and virtual soil laboratory.
# Layers (each a static library; dependencies point down only):
#   granlab_clumps <- granlab_engine <- granlab_analysis <- granlab_lab <- granlab_app <- granlab (CLI)
#   granlab_calibrate (measured curves, features, fit, trace; no JSON) <- granlab_app

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(GRANLAB_NATIVE "Tune for this machine's processor (-march=native)" OFF)
option(GRANLAB_BUILD_TESTS "Build the Catch2 test suite" ON)
option(GRANLAB_BUILD_BENCHMARKS "Build the benchmarks" ON)
# The sanitizer build (.ci/sanitize.sh): AddressSanitizer and UndefinedBehaviorSanitizer
# with float-cast-overflow, every finding fatal, and a test executable of the fast cases
# only (tests/CMakeLists.txt), so that CI can afford it.
option(GRANLAB_SANITIZE "Build under ASan and UBSan, with the fast tests only" OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(NLopt REQUIRED)
# MPI (Debian libopenmpi-dev) is optional: with it, `mpirun -n N granlab run` spreads a
# campaign's runs over the ranks (app/mpi_runner.hpp); without it nothing else changes
option(GRANLAB_MPI "Spread campaigns over MPI ranks when MPI is found" ON)
if(GRANLAB_MPI)
  find_package(MPI COMPONENTS C)
endif()
# voro++ (Debian voro++-dev) ships no CMake package
find_path(VORO_INCLUDE_DIR voro++/voro++.hh REQUIRED)
find_library(VORO_LIBRARY voro++ REQUIRED)

add_compile_options(-Wall -Wextra -Wno-unknown-pragmas)
if(GRANLAB_SANITIZE)
  set(granlab_sanitizers -fsanitize=address,undefined,float-cast-overflow
                         -fno-sanitize-recover=undefined,float-cast-overflow -fno-omit-frame-pointer)
  add_compile_options(${granlab_sanitizers})
  add_link_options(${granlab_sanitizers})
endif()
if(GRANLAB_NATIVE)
  add_compile_options(-march=native)
endif()

add_library(granlab_clumps STATIC clumps/clump_template.cpp clumps/scale.cpp)
target_include_directories(granlab_clumps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granlab_clumps PUBLIC Eigen3::Eigen)

add_library(granlab_engine STATIC engine/material.cpp engine/contact_law.cpp engine/world.cpp engine/neighbours.cpp
                                   engine/contacts.cpp engine/integrate.cpp engine/energy.cpp engine/world_state.cpp
                                   engine/thread_clock.cpp)
target_link_libraries(granlab_engine PUBLIC granlab_clumps OpenMP::OpenMP_CXX)

add_library(granlab_analysis STATIC analysis/csv_output.cpp analysis/wall_stress.cpp analysis/micro_measures.cpp analysis/macro.cpp analysis/hdf5_output.cpp
                                    analysis/shape.cpp analysis/band.cpp analysis/local_measures.cpp
                                    analysis/band_source.cpp analysis/stress.cpp analysis/failure_criteria.cpp)
target_link_libraries(granlab_analysis PUBLIC granlab_engine PRIVATE HDF5::HDF5 NLopt::nlopt ${VORO_LIBRARY})
target_include_directories(granlab_analysis PRIVATE ${VORO_INCLUDE_DIR})

add_library(granlab_calibrate STATIC calibrate/features.cpp calibrate/measured.cpp calibrate/trace.cpp calibrate/fit.cpp)
target_include_directories(granlab_calibrate PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(granlab_calibrate PUBLIC Eigen3::Eigen PRIVATE NLopt::nlopt)

# the laboratory, C++ only: specimens, stages, servo, membrane (no JSON, no files)
add_library(granlab_lab STATIC lab/defs.cpp lab/loose_specimen.cpp lab/specimen.cpp lab/servo.cpp lab/membrane.cpp
                               lab/stages.cpp lab/shear.cpp lab/run.cpp lab/checkpoint.cpp)
target_link_libraries(granlab_lab PUBLIC granlab_analysis)

# the command line: config readers (app/config, the only code that knows the JSON
# spelling), run folders, campaigns, band, report, shape, simulate, calibrate
add_library(granlab_app STATIC app/config/json_reader.cpp app/config/scene.cpp app/config/run_config.cpp
                               app/config/calibrate_config.cpp
                               app/run_folder.cpp app/simulate.cpp app/campaign.cpp app/shape_tool.cpp
                               app/output_folder.cpp app/gnuplot.cpp app/calibrate_tool.cpp app/calibrate_report.cpp
                               app/band_tool.cpp app/report.cpp app/study_tool.cpp app/study_stats.cpp app/slurm.cpp app/mpi_runner.cpp)
target_link_libraries(granlab_app PUBLIC granlab_lab granlab_calibrate nlohmann_json::nlohmann_json)
target_compile_definitions(granlab_app PUBLIC GRANLAB_VERSION="${PROJECT_VERSION}")
if(MPI_C_FOUND)
  target_link_libraries(granlab_app PRIVATE MPI::MPI_C)
  target_compile_definitions(granlab_app PRIVATE GRANLAB_HAVE_MPI)
  message(STATUS "granlab: MPI found: mpirun -n N granlab run spreads a campaign over the ranks")
endif()

add_executable(granlab app/main.cpp)
target_link_libraries(granlab PRIVATE granlab_app CLI11::CLI11)

if(GRANLAB_SANITIZE)
  # the DEM loops at -O1, so that the sanitized tests run in minutes; the rest (config
  # readers, command line, tests: most of the compile time) as the build type says
  foreach(lib granlab_clumps granlab_engine granlab_analysis granlab_lab)
    target_compile_options(${lib} PRIVATE -O1)
  endforeach()
endif()

if(GRANLAB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GRANLAB_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
