add_library(dexpbd_simulation STATIC
  src/simulation.cpp
)
add_library(dexpbd::simulation ALIAS dexpbd_simulation)
target_include_directories(dexpbd_simulation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(dexpbd_simulation SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIRS})
target_compile_definitions(dexpbd_simulation PRIVATE ${BULLET_DEFINITIONS})
target_link_libraries(dexpbd_simulation PUBLIC dexpbd::core dexpbd::constraints dexpbd::planning
  PRIVATE ${BULLET_LIBRARIES})
dexpbd_warnings(dexpbd_simulation)
