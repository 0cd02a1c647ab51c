cmake_minimum_required(VERSION 3.25)
project(Sonopilot VERSION 0.1.0 DESCRIPTION "Robot-assisted carotid ultrasound console" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SONOPILOT_WERROR "Treat compiler warnings as errors" OFF)
option(SONOPILOT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SONOPILOT_BUILD_TESTS "Build the test suite" ON)

include(cmake/SonopilotTargets.cmake)

find_package(Qt6 6.4 REQUIRED COMPONENTS Core Test LinguistTools)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(SDL2 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SocketCan REQUIRED IMPORTED_TARGET libsocketcan)

if(SONOPILOT_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(engine)
add_subdirectory(bench)
add_subdirectory(app)
add_subdirectory(installer)
if(SONOPILOT_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# clang-format over every tracked C++ source; `format-check` fails on any difference, `format` rewrites.
find_program(CLANG_FORMAT_EXE NAMES clang-format-14 clang-format)
if(CLANG_FORMAT_EXE)
  file(GLOB_RECURSE SONOPILOT_FORMAT_SOURCES CONFIGURE_DEPENDS
       ${PROJECT_SOURCE_DIR}/app/*.cpp ${PROJECT_SOURCE_DIR}/app/*.hpp
       ${PROJECT_SOURCE_DIR}/engine/*.cpp ${PROJECT_SOURCE_DIR}/engine/*.hpp
       ${PROJECT_SOURCE_DIR}/ui/*.cpp ${PROJECT_SOURCE_DIR}/ui/*.hpp
       ${PROJECT_SOURCE_DIR}/bench/*.cpp ${PROJECT_SOURCE_DIR}/bench/*.hpp
       ${PROJECT_SOURCE_DIR}/tests/*.cpp ${PROJECT_SOURCE_DIR}/tests/*.hpp)
  add_custom_target(format-check
    COMMAND ${CLANG_FORMAT_EXE} --dry-run --Werror ${SONOPILOT_FORMAT_SOURCES}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} COMMENT "Checking clang-format" VERBATIM)
  add_custom_target(format
    COMMAND ${CLANG_FORMAT_EXE} -i ${SONOPILOT_FORMAT_SOURCES}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} COMMENT "Running clang-format" VERBATIM)
endif()
