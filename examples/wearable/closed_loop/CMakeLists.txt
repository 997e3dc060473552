# wroma_closed_loop: the trial with the whole device in the loop (the simulator renders along the
# simulated user's motion, rgbdvio estimates the pose, NanoDet detects the bowl) and the
# continuous user model. Needs the simulator library (rgbdvio::sim) and the NanoDet detector.
if(NOT TARGET rgbdvio::sim)
  message(STATUS "wroma_closed_loop: rgbdvio::sim not available, the closed-loop trial is not built")
  return()
endif()

add_library(wroma_closed_loop STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/user_model.cpp
                                     ${CMAKE_CURRENT_SOURCE_DIR}/src/closed_loop_trial.cpp)
target_include_directories(wroma_closed_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(wroma_closed_loop PUBLIC wroma_device wroma_detection PRIVATE rgbdvio::sim)
target_compile_options(wroma_closed_loop PRIVATE -Wall -Wextra -Wpedantic)

if(WROMA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # One program, one unity translation unit: each file alone parsed the same headers again.
  add_executable(wroma_closed_loop_tests ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_user_model.cpp
                                         ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_closed_loop_trial.cpp
                                         ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_object_centre.cpp)
  set_target_properties(wroma_closed_loop_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  target_link_libraries(wroma_closed_loop_tests PRIVATE wroma_closed_loop rgbdvio::sim GTest::gtest_main)
  target_compile_options(wroma_closed_loop_tests PRIVATE -Wall -Wextra -Wpedantic)
  target_compile_definitions(wroma_closed_loop_tests PRIVATE WROMA_TEST_MODEL_DIR="${WROMA_MODEL_DIR}"
                                                             WROMA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../..")
  gtest_discover_tests(wroma_closed_loop_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 COST 20)
endif()

add_executable(wroma_detect_frames ${CMAKE_CURRENT_SOURCE_DIR}/tools/wroma_detect_frames.cpp)
target_link_libraries(wroma_detect_frames PRIVATE wroma_detection opencv_imgcodecs)
target_compile_options(wroma_detect_frames PRIVATE -Wall -Wextra -Wpedantic)
