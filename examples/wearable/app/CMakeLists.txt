# Programs: the device loop on a dataset, and the closed-loop trial.
add_executable(wroma_trial ${CMAKE_CURRENT_SOURCE_DIR}/wroma_trial.cpp)
target_link_libraries(wroma_trial PRIVATE wroma_device)
target_compile_options(wroma_trial PRIVATE -Wall -Wextra -Wpedantic)

add_executable(wroma_device_loop ${CMAKE_CURRENT_SOURCE_DIR}/wroma_device_loop.cpp)
target_link_libraries(wroma_device_loop PRIVATE wroma_device opencv_imgproc opencv_imgcodecs)
target_compile_options(wroma_device_loop PRIVATE -Wall -Wextra -Wpedantic)
# The real detector (NanoDet through cv::dnn) when the detection library carries it.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/../detection/src/nanodet_detector.cpp)
  option(WROMA_APP_WITH_NANODET "wroma_device_loop: offer --detector nanodet" ON)
  if(WROMA_APP_WITH_NANODET)
    target_compile_definitions(wroma_device_loop PRIVATE WROMA_HAVE_NANODET=1)
  endif()
endif()
