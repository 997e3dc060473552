# rgbdvio_ros_node: a ROS1 node for VINS-RGBD users, built with plain CMake (no catkin) against
# Debian's ROS1 development packages (libroscpp-dev, libsensor-msgs-dev, libnav-msgs-dev,
# libtf2-ros-dev, libdiagnostic-msgs-dev), found through their pkg-config files. It links rgbdvio
# like any user project: standalone it finds the installed package; inside the rgbdvio build it
# uses the target being built. RGBDVIO_WITH_ROS1: AUTO (build if found), ON (required), OFF.
cmake_minimum_required(VERSION 3.16)
project(rgbdvio_ros1 LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(NOT TARGET rgbdvio::rgbdvio)
  find_package(rgbdvio 0.1 REQUIRED)
endif()
include(GNUInstallDirs)
find_package(Threads REQUIRED)
if(RGBDVIO_BUILD_TESTS)
  enable_testing()
  find_package(GTest)
  include(GoogleTest)
endif()

set(RGBDVIO_WITH_ROS1 AUTO CACHE STRING "ROS1 node (examples/ros1): AUTO, ON or OFF")
set_property(CACHE RGBDVIO_WITH_ROS1 PROPERTY STRINGS AUTO ON OFF)
set(_ros1_found OFF)
set(_ros1_missing)
if(NOT RGBDVIO_WITH_ROS1 STREQUAL "OFF")
  find_package(PkgConfig)
  if(PKG_CONFIG_FOUND)
    pkg_check_modules(RGBDVIO_ROS1 IMPORTED_TARGET roscpp tf2_ros)
  endif()
  if(NOT RGBDVIO_ROS1_FOUND)
    list(APPEND _ros1_missing "roscpp.pc/tf2_ros.pc (libroscpp-dev libtf2-ros-dev)")
  endif()
  # Message headers have no pkg-config file.
  foreach(_hdr sensor_msgs/Image.h sensor_msgs/CompressedImage.h sensor_msgs/PointCloud2.h nav_msgs/Odometry.h
               nav_msgs/Path.h diagnostic_msgs/DiagnosticArray.h)
    string(MAKE_C_IDENTIFIER "RGBDVIO_ROS1_INC_${_hdr}" _var)
    find_path(${_var} ${_hdr})
    if(NOT ${_var})
      list(APPEND _ros1_missing ${_hdr})
    endif()
  endforeach()
  if(NOT _ros1_missing)
    set(_ros1_found ON)
  endif()
endif()

set(_ros1_packages "libroscpp-dev libsensor-msgs-dev libnav-msgs-dev libtf2-ros-dev libdiagnostic-msgs-dev")
if(_ros1_found)
  add_executable(rgbdvio_ros_node rgbdvio_ros_node.cpp)
  target_link_libraries(rgbdvio_ros_node PRIVATE rgbdvio::rgbdvio PkgConfig::RGBDVIO_ROS1 Threads::Threads)
  if(COMMAND rgbdvio_set_warnings)
    rgbdvio_set_warnings(rgbdvio_ros_node)
  endif()
  set_target_properties(rgbdvio_ros_node PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
                                                    INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  # A ROS package folder (package.xml, launch/, rviz/, the node) for roslaunch and rosrun:
  # ROS_PACKAGE_PATH=<build>/ros1 in the build tree, <prefix>/share once installed.
  set(_pkg ${CMAKE_BINARY_DIR}/ros1/rgbdvio_ros)
  configure_file(package.xml ${_pkg}/package.xml COPYONLY)
  configure_file(launch/rgbdvio.launch ${_pkg}/launch/rgbdvio.launch COPYONLY)
  configure_file(rviz/rgbdvio.rviz ${_pkg}/rviz/rgbdvio.rviz COPYONLY)
  file(CREATE_LINK ${CMAKE_BINARY_DIR}/bin/rgbdvio_ros_node ${_pkg}/rgbdvio_ros_node SYMBOLIC)
  install(TARGETS rgbdvio_ros_node RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(_share ${CMAKE_INSTALL_DATADIR}/rgbdvio_ros)
  install(FILES package.xml DESTINATION ${_share})
  install(FILES launch/rgbdvio.launch DESTINATION ${_share}/launch)
  install(FILES rviz/rgbdvio.rviz DESTINATION ${_share}/rviz)
  install(CODE "file(CREATE_LINK ../../${CMAKE_INSTALL_BINDIR}/rgbdvio_ros_node
                \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${_share}/rgbdvio_ros_node SYMBOLIC)")
  message(STATUS "rgbdvio: ROS1 node ON (examples/ros1, Debian's ROS1 packages)")
elseif(RGBDVIO_WITH_ROS1 STREQUAL "ON")
  message(FATAL_ERROR "rgbdvio: RGBDVIO_WITH_ROS1=ON but not found: ${_ros1_missing}. apt-get install ${_ros1_packages}")
elseif(RGBDVIO_WITH_ROS1 STREQUAL "OFF")
  message(STATUS "rgbdvio: ROS1 node OFF (RGBDVIO_WITH_ROS1=OFF)")
else()
  message(STATUS "rgbdvio: ROS1 node OFF (not found: ${_ros1_missing}); to enable: apt-get install ${_ros1_packages}")
endif()

# The live-input logic without ROS (pairing, IMU hand-over, the bounded queue).
if(RGBDVIO_BUILD_TESTS AND TARGET GTest::gtest_main)
  add_executable(test_ros1_frame_synchronizer test/test_frame_synchronizer.cpp)
  target_link_libraries(test_ros1_frame_synchronizer PRIVATE rgbdvio::rgbdvio GTest::gtest GTest::gtest_main)
  target_include_directories(test_ros1_frame_synchronizer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(test_ros1_frame_synchronizer TEST_PREFIX ros1. DISCOVERY_TIMEOUT 60)
endif()

# End to end on a roscore of its own: a simulated sequence written as a bag, played at 1x into
# the node, its trajectory against rgbdvio_run's on the same bag. Skipped (return code 77) only
# where ROS1 is absent.
if(RGBDVIO_BUILD_TESTS AND TARGET rgbdvio_run AND TARGET rgbdvio_sim AND TARGET rgbdvio_bag AND TARGET rgbdvio_eval)
  set(_node "")
  if(TARGET rgbdvio_ros_node AND RGBDVIO_HAVE_ROSBAG)  # the bags are written by the library
    set(_node $<TARGET_FILE:rgbdvio_ros_node>)
  endif()
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/ros1_test)
  set(_tools $<TARGET_FILE_DIR:rgbdvio_run>)
  add_test(NAME ros1_setup_simulated_bags
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros1_node_test.sh setup ${_work} ${_tools} "${_node}")
  add_test(NAME ros1_node_matches_rgbdvio_run_raw_images
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros1_node_test.sh raw ${_work} ${_tools} "${_node}")
  add_test(NAME ros1_node_matches_rgbdvio_run_compressed_colour_float_depth
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros1_node_test.sh compressed ${_work} ${_tools} "${_node}")
  # The two bags take about 1 GB: removed once the tests that play them have run.
  add_test(NAME ros1_cleanup_simulated_bags COMMAND ${CMAKE_COMMAND} -E remove -f ${_work}/raw.bag ${_work}/compressed.bag)
  set_tests_properties(ros1_setup_simulated_bags PROPERTIES FIXTURES_SETUP ros1_bags SKIP_RETURN_CODE 77 TIMEOUT 300
                       COST 25)
  set_tests_properties(ros1_cleanup_simulated_bags PROPERTIES FIXTURES_CLEANUP ros1_bags)
  set_tests_properties(ros1_node_matches_rgbdvio_run_raw_images
                       ros1_node_matches_rgbdvio_run_compressed_colour_float_depth
                       PROPERTIES FIXTURES_REQUIRED ros1_bags SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)
endif()
