add_library(dexpbd_constraints STATIC
  src/regions.cpp
  src/frames.cpp
  src/pose_constraints.cpp
  src/segment_constraints.cpp
  src/region_fit.cpp
  src/region_json.cpp
  src/hand_workspace.cpp
  src/evaluation.cpp
  src/strategy_graph.cpp
  src/learn.cpp
  src/relaxation.cpp
)
add_library(dexpbd::constraints ALIAS dexpbd_constraints)
target_include_directories(dexpbd_constraints PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_constraints PUBLIC dexpbd::core dexpbd::capture dexpbd::segmentation)
dexpbd_warnings(dexpbd_constraints)
