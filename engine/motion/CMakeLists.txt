sonopilot_engine_library(motion Motion
  SOURCES src/geometry.cpp src/kinematics.cpp src/limits.cpp src/safety_limiter.cpp
  PUBLIC_DEPS Sonopilot::Core Eigen3::Eigen)
# Eigen unoptimised is some thirty times slower, which the limiter's 10^6-cycle property test and the closed-loop
# tests cannot afford; the motion library is optimised in every build type (it keeps its debug information).
target_compile_options(sonopilot_motion PRIVATE $<$<CONFIG:Debug>:-O2>)
