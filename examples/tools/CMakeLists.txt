# Thin command-line programs (one source file each, named after it), installed with the library.
file(GLOB RGBDVIO_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/rgbdvio_*.cpp)
rgbdvio_add_programs(tool_targets "" ${RGBDVIO_TOOL_SOURCES})
foreach(t ${tool_targets})
  target_link_libraries(${t} PRIVATE rgbdvio)
  if(TARGET rgbdvio_simlib)
    target_link_libraries(${t} PRIVATE rgbdvio_simlib)
  endif()
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin
                                        INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  install(TARGETS ${t} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
