sonopilot_engine_library(sim Sim
  SOURCES src/subject.cpp src/cohort.cpp src/probe.cpp src/anatomy.cpp src/bmode.cpp src/point_spread.cpp src/tissue_contact.cpp src/rgbd.cpp src/ultrasound_source.cpp src/virtual_patient.cpp
  PUBLIC_DEPS Sonopilot::Core Sonopilot::Devices Sonopilot::Motion nlohmann_json::nlohmann_json Eigen3::Eigen opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs)
target_include_directories(sonopilot_sim PUBLIC ${OpenCV_INCLUDE_DIRS})
# Image formation and analysis unoptimised are some ten times slower, which the closed-loop scan tests cannot
# afford; like motion, this library is optimised in every build type (it keeps its debug information).
target_compile_options(sonopilot_sim PRIVATE $<$<CONFIG:Debug>:-O2>)
# The renderer's per-pixel loops (engine/sim/src/bmode.cpp) vectorise only where sqrt need not set errno; the
# arguments there are never negative.
set_source_files_properties(src/bmode.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
