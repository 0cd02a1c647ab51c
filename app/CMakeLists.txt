configure_file(version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/sonopilot/version.hpp @ONLY)

add_library(sonopilot_cli STATIC
  cli/dispatcher.cpp cli/session_log.cpp cli/config_command.cpp cli/bench_command.cpp cli/selfcheck_command.cpp
  cli/detect_command.cpp cli/simulate_command.cpp cli/scan_command.cpp)
target_include_directories(sonopilot_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sonopilot_cli PUBLIC Qt6::Core Sonopilot::Core Sonopilot::Devices Sonopilot::Ultrasound Sonopilot::Sim Sonopilot::Runtime Sonopilot::Bench opencv_imgcodecs opencv_imgproc)
sonopilot_target_defaults(sonopilot_cli)

add_executable(sonopilot main.cpp)
target_link_libraries(sonopilot PRIVATE sonopilot_cli)
sonopilot_target_defaults(sonopilot)

# The translations are compiled and embedded under :/i18n; `update_translations` refreshes the .ts files.
qt_add_translations(sonopilot
  TS_FILES ${PROJECT_SOURCE_DIR}/translations/sonopilot_en.ts ${PROJECT_SOURCE_DIR}/translations/sonopilot_ja.ts
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cli/dispatcher.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/cli/config_command.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cli/bench_command.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/cli/selfcheck_command.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cli/detect_command.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/cli/simulate_command.cpp ${CMAKE_CURRENT_SOURCE_DIR}/cli/scan_command.cpp
  RESOURCE_PREFIX /i18n
  LUPDATE_OPTIONS -no-obsolete)

install(TARGETS sonopilot RUNTIME DESTINATION bin)
