include(GoogleTest)

# One executable per unit, mirroring the source tree (tests/<stage>/<unit>_test.cpp).
function(dexpbd_test path)
  get_filename_component(name ${path} NAME_WE)
  add_executable(${name} ${path}.cpp)
  target_link_libraries(${name} PRIVATE dexpbd::core dexpbd::capture GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE
    DEXPBD_DATASETS_DIR="${DEXPBD_DATASETS_DIR}"
    DEXPBD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    DEXPBD_BINARY="$<TARGET_FILE:dexpbd>")
  dexpbd_warnings(${name})
  add_dependencies(${name} dexpbd)  # tests that run the command need it built
  gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

dexpbd_test(core/se3_test)
dexpbd_test(core/model_test)
dexpbd_test(core/kinematics_test)
dexpbd_test(core/ik_test)
dexpbd_test(core/mesh_test)
dexpbd_test(core/urdf_test)
dexpbd_test(core/robot_loader_test)
dexpbd_test(core/human_hand_test)
dexpbd_test(core/object_test)
dexpbd_test(core/scene_test)
dexpbd_test(core/collision_test)
dexpbd_test(core/rosenbrock_test)
dexpbd_test(apps/cli_test)
dexpbd_test(capture/demonstration_test)
dexpbd_test(capture/resample_test)
dexpbd_test(capture/devices_test)
dexpbd_test(capture/dexmv_test)
dexpbd_test(capture/session_test)
dexpbd_test(capture/import_test)
dexpbd_test(capture/synth_test)
dexpbd_test(capture/synth_tasks_test)
dexpbd_test(capture/rawlog_test)
# Registered when its end-to-end recall test passes (issue 4, in progress).
# dexpbd_test(segmentation/segmentation_test dexpbd::segmentation)
dexpbd_test(constraints/regions_test dexpbd::constraints)
dexpbd_test(constraints/frames_test dexpbd::constraints)
