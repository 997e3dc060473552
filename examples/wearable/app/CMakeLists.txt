# Programs: the device loop on a dataset, and the closed-loop trial.
add_executable(wroma_trial ${CMAKE_CURRENT_SOURCE_DIR}/wroma_trial.cpp)
target_link_libraries(wroma_trial PRIVATE wroma_device)
if(TARGET wroma_closed_loop)
  target_link_libraries(wroma_trial PRIVATE wroma_closed_loop)
  target_compile_definitions(wroma_trial PRIVATE WROMA_HAVE_CLOSED_LOOP=1)
endif()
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

# End to end on a simulated sequence (needs the simulator: in-tree target or installed tool).
if(WROMA_BUILD_TESTS)
  if(TARGET rgbdvio_sim)
    set(WROMA_SIM_TOOL $<TARGET_FILE:rgbdvio_sim>)
  else()
    find_program(WROMA_SIM_TOOL rgbdvio_sim)
  endif()
  if(WROMA_SIM_TOOL)
    add_test(NAME wroma_device_loop_runs_on_a_simulated_sequence
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/smoke_test.sh ${WROMA_SIM_TOOL} $<TARGET_FILE:wroma_device_loop>
                     ${CMAKE_CURRENT_BINARY_DIR}/smoke)
    set_tests_properties(wroma_device_loop_runs_on_a_simulated_sequence PROPERTIES TIMEOUT 600 COST 20)
  endif()
endif()
