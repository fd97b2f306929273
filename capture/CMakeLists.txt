add_library(dexpbd_capture STATIC
  src/demonstration.cpp
  src/resample.cpp
  src/device_common.cpp
  src/glove.cpp
  src/tracker.cpp
  src/tactile.cpp
  src/vision.cpp
  src/npy.cpp
  src/dexmv.cpp
  src/session.cpp
  src/hand_frames.cpp
  src/contacts.cpp
  src/import.cpp
  src/synth.cpp
  src/synth_devices.cpp
  src/synth_tasks.cpp
  src/synth_task_spoon_lift.cpp
  src/synth_task_bottle_open.cpp
  src/synth_task_bottle_fridge.cpp
  src/rawlog.cpp
)
add_library(dexpbd::capture ALIAS dexpbd_capture)
target_include_directories(dexpbd_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(dexpbd_capture PUBLIC dexpbd::core PRIVATE OpenSSL::Crypto mrpt::obs mrpt::io
                                                                  mrpt::serialization mrpt::poses)
dexpbd_warnings(dexpbd_capture)
