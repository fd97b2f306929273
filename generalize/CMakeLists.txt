add_library(dexpbd_generalize STATIC
  src/problems.cpp
  src/search.cpp
  src/planning_evaluator.cpp
  src/mpi_runner.cpp
)
add_library(dexpbd::generalize ALIAS dexpbd_generalize)
target_include_directories(dexpbd_generalize PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_generalize PUBLIC dexpbd::core dexpbd::constraints dexpbd::planning
  Threads::Threads)
if(MPI_CXX_FOUND)
  target_link_libraries(dexpbd_generalize PRIVATE MPI::MPI_CXX)
  target_compile_definitions(dexpbd_generalize PRIVATE DEXPBD_HAVE_MPI=1)
endif()
dexpbd_warnings(dexpbd_generalize)
