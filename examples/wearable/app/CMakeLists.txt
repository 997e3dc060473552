# Programs: the device loop on a dataset, and the closed-loop trial.
add_executable(wroma_trial ${CMAKE_CURRENT_SOURCE_DIR}/wroma_trial.cpp)
target_link_libraries(wroma_trial PRIVATE wroma_device)
target_compile_options(wroma_trial PRIVATE -Wall -Wextra -Wpedantic)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/wroma_device_loop.cpp)
  add_executable(wroma_device_loop ${CMAKE_CURRENT_SOURCE_DIR}/wroma_device_loop.cpp)
  target_link_libraries(wroma_device_loop PRIVATE wroma_device)
  target_compile_options(wroma_device_loop PRIVATE -Wall -Wextra -Wpedantic)
endif()
