add_library(dexpbd_core STATIC
  src/error.cpp
  src/se3.cpp
  src/json_io.cpp
  src/mesh.cpp
  src/geometry.cpp
  src/model.cpp
  src/urdf.cpp
  src/robot_loader.cpp
  src/human_hand.cpp
  src/object.cpp
  src/scene.cpp
  src/kinematics.cpp
  src/ik.cpp
  src/collision.cpp
  src/collision_shape.cpp
  src/collision_query.cpp
  src/collision_motion.cpp
  src/rosenbrock.cpp
  src/hand_map.cpp
)
add_library(dexpbd::core ALIAS dexpbd_core)
target_include_directories(dexpbd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# urdfdom's exported targets do not carry include directories on Debian 12.
target_include_directories(dexpbd_core SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(dexpbd_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fcl
  PRIVATE ${urdfdom_LIBRARIES} assimp::assimp)
dexpbd_warnings(dexpbd_core)
