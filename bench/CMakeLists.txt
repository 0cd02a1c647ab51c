# Benchmarks: run by `sonopilot bench NAME [--json]`, never by ctest. Figures come from here, not from tests.
add_library(sonopilot_bench STATIC src/registry.cpp src/stats.cpp src/bench_log.cpp src/bench_ultrasound.cpp src/bench_sim.cpp src/bench_control.cpp src/bench_scan.cpp)
add_library(Sonopilot::Bench ALIAS sonopilot_bench)
target_include_directories(sonopilot_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sonopilot_bench PUBLIC Sonopilot::Core PRIVATE Sonopilot::Ultrasound Sonopilot::Sim Sonopilot::Runtime opencv_imgcodecs opencv_imgproc)
get_filename_component(_shared_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
target_compile_definitions(sonopilot_bench PRIVATE SONOPILOT_SHARED_DATA="${_shared_data}")
sonopilot_target_defaults(sonopilot_bench)
