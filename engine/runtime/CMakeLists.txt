sonopilot_engine_library(runtime Runtime
  SOURCES src/control_loop.cpp src/analysis_stage.cpp src/sequence_pilot.cpp src/scan.cpp
  PUBLIC_DEPS Sonopilot::Core Sonopilot::Motion Sonopilot::Devices Sonopilot::Sequence Sonopilot::Sim
              Sonopilot::Ultrasound nlohmann_json::nlohmann_json)
