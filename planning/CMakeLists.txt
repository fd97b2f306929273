add_library(dexpbd_planning STATIC
  src/projection.cpp
)
add_library(dexpbd::planning ALIAS dexpbd_planning)
target_include_directories(dexpbd_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_planning PUBLIC dexpbd::core dexpbd::constraints)
dexpbd_warnings(dexpbd_planning)
