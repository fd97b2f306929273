add_library(dexpbd_simulation STATIC
  src/world.cpp
  src/execution.cpp
  src/plan_execution.cpp
  src/validation.cpp
  src/settle.cpp
)
add_library(dexpbd::simulation ALIAS dexpbd_simulation)
target_include_directories(dexpbd_simulation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(dexpbd_simulation SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIRS})
# Debian ships Bullet twice: single precision (the libraries BulletConfig.cmake names) and double
# precision (*-float64, BulletConfig-float64.cmake). We use double precision: link poses must
# match the kinematics to 1e-6 m. The define must match the libraries, or btVector3/btTransform
# layouts differ between our code and Bullet's (silent memory corruption); world.cpp checks it.
set(DEXPBD_BULLET_FLOAT64_LIBRARIES BulletDynamics-float64 BulletCollision-float64
  LinearMath-float64)
target_compile_definitions(dexpbd_simulation PRIVATE BT_USE_DOUBLE_PRECISION)
target_link_libraries(dexpbd_simulation PUBLIC dexpbd::core dexpbd::constraints dexpbd::planning
  PRIVATE ${DEXPBD_BULLET_FLOAT64_LIBRARIES})
dexpbd_warnings(dexpbd_simulation)
