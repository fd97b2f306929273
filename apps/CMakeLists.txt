add_library(dexpbd_app STATIC
  src/cli.cpp
  src/cli_util.cpp
  src/world_loading.cpp
  src/cmd_info.cpp
  src/cmd_check.cpp
  src/cmd_ik.cpp
  src/progress.cpp
  src/cmd_import.cpp
  src/cmd_synth.cpp
  src/cmd_rawlog.cpp
  src/cmd_learn.cpp
  src/cmd_show.cpp
  src/cmd_relax.cpp
  src/cmd_plan.cpp
  src/cmd_bench.cpp
  src/cmd_map.cpp
  src/cmd_execute.cpp
  src/cmd_generalize.cpp
  src/cmd_run.cpp
  src/cmd_report.cpp
)
add_library(dexpbd::app ALIAS dexpbd_app)
target_include_directories(dexpbd_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_app PUBLIC dexpbd::core dexpbd::capture dexpbd::constraints dexpbd::planning
  dexpbd::mapping dexpbd::simulation dexpbd::generalize CLI11::CLI11)
target_compile_definitions(dexpbd_app PRIVATE DEXPBD_VERSION="${PROJECT_VERSION}")
dexpbd_warnings(dexpbd_app)

add_executable(dexpbd src/main.cpp)
target_link_libraries(dexpbd PRIVATE dexpbd::app)
target_compile_definitions(dexpbd PRIVATE DEXPBD_VERSION="${PROJECT_VERSION}")
dexpbd_warnings(dexpbd)

include(${CMAKE_CURRENT_SOURCE_DIR}/report/report.cmake)
