sonopilot_engine_library(sim Sim
  SOURCES src/subject.cpp src/cohort.cpp
  PUBLIC_DEPS Sonopilot::Core nlohmann_json::nlohmann_json)
