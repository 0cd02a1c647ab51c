sonopilot_engine_library(ultrasound Ultrasound
  SOURCES src/analyzer.cpp src/image_area.cpp src/cca.cpp src/wall_layers.cpp src/contact.cpp
          src/partial_cca.cpp src/overlay.cpp
          src/auto_gain.cpp src/receiver_noise.cpp src/tissue_motion.cpp
  PUBLIC_DEPS Sonopilot::Core opencv_core
  PRIVATE_DEPS opencv_imgproc)
target_include_directories(sonopilot_ultrasound PUBLIC ${OpenCV_INCLUDE_DIRS})
# Image formation and analysis unoptimised are some ten times slower, which the closed-loop scan tests cannot
# afford; like motion, this library is optimised in every build type (it keeps its debug information).
target_compile_options(sonopilot_ultrasound PRIVATE $<$<CONFIG:Debug>:-O2>)
