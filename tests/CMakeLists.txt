include(GoogleTest)

# One executable per unit, mirroring the source tree (tests/<stage>/<unit>_test.cpp).
function(dexpbd_test path)
  get_filename_component(name ${path} NAME_WE)
  add_executable(${name} ${path}.cpp)
  target_link_libraries(${name} PRIVATE dexpbd::core dexpbd::capture GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE
    DEXPBD_DATASETS_DIR="${DEXPBD_DATASETS_DIR}"
    DEXPBD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    DEXPBD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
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
dexpbd_test(apps/learn_cli_test)
dexpbd_test(apps/run_cli_test)
dexpbd_test(capture/demonstration_test)
dexpbd_test(capture/resample_test)
dexpbd_test(capture/devices_test)
dexpbd_test(capture/dexmv_test)
dexpbd_test(capture/session_test)
dexpbd_test(capture/import_test)
dexpbd_test(capture/synth_test)
dexpbd_test(capture/synth_tasks_test)
dexpbd_test(capture/rawlog_test)
dexpbd_test(segmentation/segmentation_test dexpbd::segmentation)
dexpbd_test(constraints/regions_test dexpbd::constraints)
dexpbd_test(constraints/frames_test dexpbd::constraints)
dexpbd_test(constraints/hand_workspace_test dexpbd::constraints)
dexpbd_test(constraints/evaluation_test dexpbd::constraints)
dexpbd_test(constraints/strategy_graph_test dexpbd::constraints)
dexpbd_test(core/hand_map_test dexpbd::core)
dexpbd_test(planning/projection_test dexpbd::planning)
dexpbd_test(planning/cbirrt_test dexpbd::planning)
dexpbd_test(planning/goal_sampling_test dexpbd::planning)
dexpbd_test(planning/ompl_baseline_test dexpbd::planning)
dexpbd_test(planning/contact_projection_test dexpbd::planning)
dexpbd_test(planning/strategy_planner_test dexpbd::planning)
dexpbd_test(planning/trajectory_test dexpbd::planning)
# Each later stage lists its own tests (owned with the stage's sources).
include(${CMAKE_CURRENT_SOURCE_DIR}/mapping/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/simulation/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/generalize/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/report/tests.cmake)
# The command reference (docs/reference/) is generated from the CLI's --help: fails when stale.
add_test(NAME cli_reference_up_to_date
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/gen-cli-reference.sh --check $<TARGET_FILE:dexpbd>
          ${PROJECT_SOURCE_DIR}/docs/reference)
