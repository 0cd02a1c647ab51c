sonopilot_engine_library(ultrasound Ultrasound
  SOURCES src/analyzer.cpp src/image_area.cpp src/cca.cpp src/wall_layers.cpp src/contact.cpp
          src/partial_cca.cpp src/overlay.cpp
  PUBLIC_DEPS Sonopilot::Core opencv_core
  PRIVATE_DEPS opencv_imgproc)
target_include_directories(sonopilot_ultrasound PUBLIC ${OpenCV_INCLUDE_DIRS})
