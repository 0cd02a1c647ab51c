# Shared compile settings for every Sonopilot target.
function(sonopilot_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
                                           # designated initializers leave members at their defaults on purpose
                                           -Wno-missing-field-initializers)
  if(SONOPILOT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(SONOPILOT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# An engine library: sources under src/, public headers under include/sonopilot/<name>/, alias Sonopilot::<Alias>.
# Only the dependencies named here are linked, so the build enforces the dependency direction.
function(sonopilot_engine_library name alias)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(sonopilot_${name} STATIC ${ARG_SOURCES})
  add_library(Sonopilot::${alias} ALIAS sonopilot_${name})
  target_include_directories(sonopilot_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(sonopilot_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  sonopilot_target_defaults(sonopilot_${name})
  set_property(GLOBAL APPEND PROPERTY SONOPILOT_ENGINE_LIBRARIES sonopilot_${name})
endfunction()
