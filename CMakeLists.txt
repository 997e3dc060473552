cmake_minimum_required(VERSION 3.16)
project(rgbdvio VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Tightly-coupled RGB-D visual-inertial odometry")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build shared libraries" ON)
option(RGBDVIO_BUILD_TESTS "Build the unit tests" ON)
option(RGBDVIO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(RGBDVIO_BUILD_TOOLS "Build the command-line tools (rgbdvio_sim, rgbdvio_eval, ...)" ON)
option(RGBDVIO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RGBDVIO_BUILD_EXAMPLES "Build the W-ROMA wearable example (examples/wearable)" ON)
option(RGBDVIO_WERROR "Treat the project's own warnings as errors" OFF)
option(RGBDVIO_BUILD_PYTHON "Build the Python module rgbdvio when pybind11 and the Python headers are found" ON)

include(GNUInstallDirs)
include(cmake/RgbdvioHelpers.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.0 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs video calib3d features2d)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # the simulator's PNG encoder (sim/png_encoder.h)

configure_file(cmake/version.h.in ${CMAKE_CURRENT_BINARY_DIR}/generated/rgbdvio/version.h @ONLY)

# ---- core library: every src/<module>/*.cpp except the simulator --------------------------
file(GLOB RGBDVIO_CORE_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/imu/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/io/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/eval/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/frontend/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/init/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/factors/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/estimator/*.cpp)
add_library(rgbdvio ${RGBDVIO_CORE_SOURCES})
add_library(rgbdvio::rgbdvio ALIAS rgbdvio)
# The corner response's square root vectorizes only without errno (its argument is never negative).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/frontend/shi_tomasi_detector.cpp
                              PROPERTIES COMPILE_OPTIONS -fno-math-errno)
endif()
# The HTML viewer (eval/html_viewer.h) inlines three.js, read at run time from this folder.
set(RGBDVIO_THREE_JS_DIR /usr/share/javascript/three CACHE PATH
    "three.js in the layout of Debian's libjs-three, inlined by rgbdvio_run/rgbdvio_eval --html")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/eval/html_viewer.cpp
                            PROPERTIES COMPILE_DEFINITIONS RGBDVIO_THREE_JS_DIR="${RGBDVIO_THREE_JS_DIR}")
target_include_directories(rgbdvio PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen and OpenCV types appear in public headers, Ceres in the factor headers (factors/,
# estimator internals) only: geometry/ and imu/ compile without either.
target_link_libraries(rgbdvio
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} Ceres::ceres
  PRIVATE Threads::Threads)
target_include_directories(rgbdvio SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
set_target_properties(rgbdvio PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
                                         EXPORT_NAME rgbdvio POSITION_INDEPENDENT_CODE ON)
rgbdvio_set_warnings(rgbdvio)
# A shared library must not leave symbols for its users to resolve (catches a missing
# Eigen module include at the library's link, not at some test's).
if(BUILD_SHARED_LIBS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_link_options(rgbdvio PRIVATE -Wl,--no-undefined)
endif()
# Optional readers compiled in when their dependencies are installed (ROS1 bags).
include(cmake/RgbdvioRosbag.cmake OPTIONAL)

# ---- simulator library ------------------------------------------------------------------
file(GLOB RGBDVIO_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/sim/*.cpp)
if(RGBDVIO_SIM_SOURCES)
  # Target rgbdvio_simlib (file librgbdvio_sim.so, imported as rgbdvio::sim), so that the
  # command-line tool can be called rgbdvio_sim.
  add_library(rgbdvio_simlib ${RGBDVIO_SIM_SOURCES})
  add_library(rgbdvio::sim ALIAS rgbdvio_simlib)
  target_link_libraries(rgbdvio_simlib PUBLIC rgbdvio PRIVATE Threads::Threads ZLIB::ZLIB)
  set_target_properties(rgbdvio_simlib PROPERTIES OUTPUT_NAME rgbdvio_sim VERSION ${PROJECT_VERSION}
                                                  SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR}
                                                  EXPORT_NAME sim POSITION_INDEPENDENT_CODE ON)
  if(BUILD_SHARED_LIBS AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_link_options(rgbdvio_simlib PRIVATE -Wl,--no-undefined)
  endif()
  rgbdvio_set_warnings(rgbdvio_simlib)
  set(RGBDVIO_EXPORTED_TARGETS rgbdvio rgbdvio_simlib)
else()
  set(RGBDVIO_EXPORTED_TARGETS rgbdvio)
endif()

if(RGBDVIO_BUILD_TOOLS)
  add_subdirectory(examples/tools)
endif()
if(RGBDVIO_BUILD_EXAMPLES)
  add_subdirectory(examples/quickstart)  # the README's API example
  add_subdirectory(examples/wearable)
endif()
if(RGBDVIO_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(RGBDVIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RGBDVIO_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
# The ROS1 node (examples/ros1), built when Debian's ROS1 development packages are present.
if(RGBDVIO_BUILD_EXAMPLES)
  add_subdirectory(examples/ros1)
endif()

# ---- install and CMake package ----------------------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS ${RGBDVIO_EXPORTED_TARGETS} EXPORT rgbdvioTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/rgbdvio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/generated/rgbdvio/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/rgbdvio)
install(EXPORT rgbdvioTargets NAMESPACE rgbdvio:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rgbdvio)
configure_package_config_file(cmake/rgbdvioConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/rgbdvioConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rgbdvio)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rgbdvioConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rgbdvioConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/rgbdvioConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rgbdvio)
