add_library(dexpbd_mapping STATIC
  src/mapping.cpp
)
add_library(dexpbd::mapping ALIAS dexpbd_mapping)
target_include_directories(dexpbd_mapping PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_mapping PUBLIC dexpbd::core dexpbd::constraints
  PRIVATE CGAL::CGAL Spectra::Spectra)
dexpbd_warnings(dexpbd_mapping)
