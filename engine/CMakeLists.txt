# The engine: libraries with no QtWidgets and no VTK. Each is a target Sonopilot::<Name> that links only what it
# needs, so the dependency direction (runtime -> services -> algorithms -> core) is enforced by the build.
# Libraries are added here as the issues that bring their code land (see docs/architecture.md).
add_subdirectory(core)
add_subdirectory(devices)
add_subdirectory(ultrasound)
add_subdirectory(motion)
add_subdirectory(sim)
add_subdirectory(sequence)
add_subdirectory(runtime)

get_property(_engine_libs GLOBAL PROPERTY SONOPILOT_ENGINE_LIBRARIES)
foreach(lib IN LISTS _engine_libs)
  foreach(forbidden Qt6::Widgets Qt6::Gui Qt6::OpenGLWidgets VTK::RenderingCore)
    get_target_property(_deps ${lib} LINK_LIBRARIES)
    if(_deps AND forbidden IN_LIST _deps)
      message(FATAL_ERROR "${lib} links ${forbidden}: engine libraries must not depend on widgets or VTK")
    endif()
  endforeach()
endforeach()
