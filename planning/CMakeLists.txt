add_library(dexpbd_planning STATIC
  src/projection.cpp
  src/cbirrt.cpp
  src/goal_sampling.cpp
  src/ompl_baseline.cpp
  src/contact_projection.cpp
  src/state_collision.cpp
  src/strategy_planner.cpp
  src/plan_file.cpp
  src/trajectory.cpp
)
add_library(dexpbd::planning ALIAS dexpbd_planning)
target_include_directories(dexpbd_planning PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(dexpbd_planning SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
target_link_libraries(dexpbd_planning PUBLIC dexpbd::core dexpbd::constraints ${OMPL_LIBRARIES})
dexpbd_warnings(dexpbd_planning)
