sonopilot_engine_library(sequence Sequence
  SOURCES src/params.cpp src/feedback.cpp src/surface_path.cpp src/lumen_profile.cpp src/probe_sequence.cpp src/sequence_states.cpp
  PUBLIC_DEPS Sonopilot::Core Sonopilot::Motion Sonopilot::Ultrasound Eigen3::Eigen)
