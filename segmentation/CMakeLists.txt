add_library(dexpbd_segmentation STATIC
  src/activity.cpp
  src/segmentation.cpp
  src/consistency.cpp
  src/scoring.cpp
)
add_library(dexpbd::segmentation ALIAS dexpbd_segmentation)
target_include_directories(dexpbd_segmentation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_segmentation PUBLIC dexpbd::core dexpbd::capture)
dexpbd_warnings(dexpbd_segmentation)
