# The README's API example (README.md, "Using the library"): built with the project and run by
# the test suite on a simulated sequence; not installed.
add_executable(rgbdvio_quickstart quickstart.cpp)
target_link_libraries(rgbdvio_quickstart PRIVATE rgbdvio)
rgbdvio_set_warnings(rgbdvio_quickstart)
set_target_properties(rgbdvio_quickstart PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
