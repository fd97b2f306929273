add_library(dexpbd_generalize STATIC
  src/generalize.cpp
)
add_library(dexpbd::generalize ALIAS dexpbd_generalize)
target_include_directories(dexpbd_generalize PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_generalize PUBLIC dexpbd::core dexpbd::constraints dexpbd::planning)
dexpbd_warnings(dexpbd_generalize)
