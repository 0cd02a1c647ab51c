sonopilot_engine_library(runtime Runtime
  SOURCES src/control_loop.cpp
  PUBLIC_DEPS Sonopilot::Core Sonopilot::Motion Sonopilot::Devices)
