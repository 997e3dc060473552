# A user project: it knows nothing of the rgbdvio source tree, only the installed package.
cmake_minimum_required(VERSION 3.16)
project(rgbdvio_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(rgbdvio 0.1 REQUIRED)

add_executable(rgbdvio_consumer main.cpp)
target_link_libraries(rgbdvio_consumer PRIVATE rgbdvio::rgbdvio)

# A user's own sliding window from the public window classes (examples/custom_window), when
# the test hands over its source.
if(CUSTOM_WINDOW_SOURCE)
  add_executable(custom_window ${CUSTOM_WINDOW_SOURCE})
  target_link_libraries(custom_window PRIVATE rgbdvio::rgbdvio rgbdvio::sim)
endif()
