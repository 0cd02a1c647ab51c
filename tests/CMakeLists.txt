# QtTest executables run by CTest. Labels: unit, integration, gui; tests of engine libraries also carry `engine`
# (the sanitizer run in .ci/run builds and runs exactly those, through the `engine-tests` target).
set(CMAKE_AUTOMOC ON)
get_filename_component(SONOPILOT_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
add_custom_target(engine-tests)

function(sonopilot_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE Qt6::Test ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    SONOPILOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SONOPILOT_SHARED_DATA="${SONOPILOT_SHARED_DATA}")
  sonopilot_target_defaults(${name})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${ARG_LABELS}" ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
  if("engine" IN_LIST ARG_LABELS)
    add_dependencies(engine-tests ${name})
  endif()
endfunction()

sonopilot_test(test_config SOURCES unit/test_config.cpp LIBS Sonopilot::Core LABELS unit engine)
sonopilot_test(test_log SOURCES unit/test_log.cpp LIBS Sonopilot::Core LABELS unit engine)
sonopilot_test(test_core_basics SOURCES unit/test_core_basics.cpp LIBS Sonopilot::Core LABELS unit engine)
sonopilot_test(test_devices SOURCES unit/test_devices.cpp
  LIBS Sonopilot::Devices opencv_imgcodecs SDL2::SDL2 LABELS unit engine)
sonopilot_test(test_bench_stats SOURCES unit/test_bench_stats.cpp LIBS Sonopilot::Bench LABELS unit)

sonopilot_test(test_cli SOURCES integration/test_cli.cpp LIBS nlohmann_json::nlohmann_json LABELS integration)
target_compile_definitions(test_cli PRIVATE SONOPILOT_BIN="$<TARGET_FILE:sonopilot>")
add_dependencies(test_cli sonopilot)

add_library(sonopilot_test_support STATIC support/synthetic_bmode.cpp)
target_include_directories(sonopilot_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sonopilot_test_support PUBLIC opencv_core opencv_imgproc)
sonopilot_target_defaults(sonopilot_test_support)

sonopilot_test(test_ultrasound_synthetic SOURCES unit/test_ultrasound_synthetic.cpp
  LIBS Sonopilot::Ultrasound sonopilot_test_support LABELS unit engine)
sonopilot_test(test_ultrasound_real SOURCES unit/test_ultrasound_real.cpp
  LIBS Sonopilot::Ultrasound opencv_imgcodecs LABELS unit engine)
sonopilot_test(test_ultrasound_alloc SOURCES unit/test_ultrasound_alloc.cpp
  LIBS Sonopilot::Ultrasound sonopilot_test_support LABELS unit engine)
sonopilot_test(test_sim_subject SOURCES unit/test_sim_subject.cpp LIBS Sonopilot::Sim LABELS unit engine)
sonopilot_test(test_sim_bmode SOURCES unit/test_sim_bmode.cpp
  LIBS Sonopilot::Sim Sonopilot::Ultrasound opencv_imgproc opencv_imgcodecs LABELS unit engine)
sonopilot_test(test_sim_tissue SOURCES unit/test_sim_tissue.cpp LIBS Sonopilot::Sim LABELS unit engine)
sonopilot_test(test_sim_rgbd SOURCES unit/test_sim_rgbd.cpp
  LIBS Sonopilot::Sim opencv_imgcodecs nlohmann_json::nlohmann_json LABELS unit engine)
sonopilot_test(test_motion_kinematics SOURCES unit/test_motion_kinematics.cpp LIBS Sonopilot::Motion LABELS unit engine)
sonopilot_test(test_motion_limiter SOURCES unit/test_motion_limiter.cpp LIBS Sonopilot::Motion LABELS unit engine)
target_compile_options(test_motion_limiter PRIVATE $<$<CONFIG:Debug>:-O2>)  # as the motion library, for Eigen
sonopilot_test(test_canopen SOURCES unit/test_canopen.cpp LIBS Sonopilot::Devices LABELS unit engine)
sonopilot_test(test_control_loop SOURCES unit/test_control_loop.cpp LIBS Sonopilot::Runtime LABELS unit engine)
sonopilot_test(test_sim_plant SOURCES unit/test_sim_plant.cpp LIBS Sonopilot::Runtime Sonopilot::Sim LABELS unit engine)
sonopilot_test(test_sequence SOURCES unit/test_sequence.cpp LIBS Sonopilot::Sequence LABELS unit engine)
sonopilot_test(test_auto_gain SOURCES unit/test_auto_gain.cpp LIBS Sonopilot::Runtime LABELS unit engine)
sonopilot_test(test_scan SOURCES integration/test_scan.cpp LIBS Sonopilot::Runtime LABELS integration)
# Its cohort rows run 30 and 120 closed-loop scans: the hard 120 takes 5 min in the Debug build on this 2-core VM
# alone, over QtTest's 300 s default per function and, with the rest, CTest's 600 s default per test when the
# machine is shared. The limits are there to catch a hang, not to time the scans.
set_tests_properties(test_scan PROPERTIES
  ENVIRONMENT "QT_QPA_PLATFORM=offscreen;QTEST_FUNCTION_TIMEOUT=1800000" TIMEOUT 2400)
sonopilot_test(test_joystick SOURCES unit/test_joystick.cpp LIBS Sonopilot::Runtime SDL2::SDL2 LABELS unit engine)
