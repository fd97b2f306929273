add_library(dexpbd_mapping STATIC
  src/surface.cpp
  src/cgal_tools.cpp
  src/spectral.cpp
  src/intrinsic.cpp
  src/extrinsic.cpp
  src/correspondence.cpp
  src/transfer.cpp
  src/graph_mapping.cpp
  src/evaluation.cpp
)
add_library(dexpbd::mapping ALIAS dexpbd_mapping)
target_include_directories(dexpbd_mapping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_mapping PUBLIC dexpbd::core dexpbd::constraints
  PRIVATE CGAL::CGAL Spectra::Spectra)
# CGAL's heat method and remeshing use Eigen's sparse solvers (only src/cgal_tools.cpp).
set_source_files_properties(src/cgal_tools.cpp PROPERTIES COMPILE_DEFINITIONS CGAL_EIGEN3_ENABLED)
dexpbd_warnings(dexpbd_mapping)
