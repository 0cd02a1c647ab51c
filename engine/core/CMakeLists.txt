sonopilot_engine_library(core Core
  SOURCES src/config.cpp src/config_schema.cpp src/log.cpp src/log_sinks.cpp src/paths.cpp src/frames.cpp src/clock.cpp src/parse.cpp
  PUBLIC_DEPS nlohmann_json::nlohmann_json Threads::Threads)
