cmake_minimum_required(VERSION 3.22)
project(dexpbd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(DEXPBD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(DEXPBD_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(DEXPBD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(DEXPBD_WERROR "Treat warnings as errors" OFF)

if(DEXPBD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  # The sanitizers' instrumentation makes GCC 12 report -Wmaybe-uninitialized inside
  # libstdc++ (std::function in <regex>); the Release build keeps the warning on.
  add_compile_options(-Wno-maybe-uninitialized)
  # Under __SANITIZE_ADDRESS__ Eigen switches to its hand-made aligned allocator, while the
  # Debian libraries (OMPL) were built with the plain malloc one: Eigen's inline functions
  # shared with them then free pointers the other allocated (ASan: bad-free in
  # ompl::base::ProjectionMatrix::ComputeRandom). ASan's malloc is 16-byte aligned on x86-64,
  # like glibc's, so keep Eigen's usual choice.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(assimp REQUIRED)
find_package(fcl REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256 checksums for provenance
# Demonstrations as MRPT rawlogs (capture/src/rawlog.cpp); imported targets mrpt::<component>.
find_package(MRPT 2.5 REQUIRED COMPONENTS obs io serialization poses)
# OMPL 1.5 (Debian 12): state spaces, nearest neighbours, validity checking, the baseline
# planners. Its config sets OMPL_INCLUDE_DIRS / OMPL_LIBRARIES (no imported target).
find_package(ompl 1.5 REQUIRED)
# Physics (simulation/): Bullet 3.24 incl. Featherstone multibodies; config sets BULLET_* vars.
find_package(Bullet REQUIRED)
# Mesh processing for surface correspondence (mapping/): CGAL 5.5 (header-only) and Spectra's
# sparse eigensolvers (Laplace-Beltrami eigenfunctions).
find_package(CGAL REQUIRED)
find_package(spectra REQUIRED)
# Distributed generalisation (generalize/): optional, on by default when Open MPI is found.
option(DEXPBD_WITH_MPI "Build MPI support for dexpbd generalize --mpi" ON)
if(DEXPBD_WITH_MPI)
  find_package(MPI COMPONENTS CXX)
endif()

# Warnings for our own targets only (dependency headers are included as SYSTEM).
function(dexpbd_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  # GCC 12 reports -Wrestrict false positives inside libstdc++'s std::string operator+
  # (GCC PR 105651); the warning names no line of ours.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  if(DEXPBD_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

set(DEXPBD_DATASETS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/datasets")

add_subdirectory(core)
add_subdirectory(capture)
add_subdirectory(segmentation)
add_subdirectory(constraints)
add_subdirectory(planning)
add_subdirectory(mapping)
add_subdirectory(simulation)
add_subdirectory(generalize)
add_subdirectory(apps)

if(DEXPBD_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DEXPBD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
