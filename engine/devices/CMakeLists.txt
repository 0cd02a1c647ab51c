sonopilot_engine_library(devices Devices
  SOURCES src/device_status.cpp src/image_folder_source.cpp src/socketcan.cpp src/in_process_can.cpp src/canopen.cpp src/canopen_master.cpp
          src/cia402_simulator.cpp src/simulated_can_bus.cpp src/simulated_drives.cpp src/tum_rgbd_source.cpp src/sdl_joystick.cpp src/joystick.cpp
          src/self_check.cpp
  PUBLIC_DEPS Sonopilot::Core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs SDL2::SDL2 PkgConfig::SocketCan)
target_include_directories(sonopilot_devices PUBLIC ${OpenCV_INCLUDE_DIRS})
