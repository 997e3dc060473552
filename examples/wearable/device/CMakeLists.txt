# wroma_device: guidance (hand frame, cases I-III, eight sectors), safety, the haptic protocol
# and its transports, speech, and the closed-loop trial. The receiver's C decoder is compiled
# from the Arduino sketch's folder so phone and haptic unit share one implementation of it.
enable_language(C)

set(WROMA_ARDUINO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../arduino/wroma_haptics)
file(GLOB WROMA_DEVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(wroma_device STATIC ${WROMA_DEVICE_SOURCES} ${WROMA_ARDUINO_DIR}/wroma_haptic_decoder.c)
target_include_directories(wroma_device PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${WROMA_ARDUINO_DIR})
target_link_libraries(wroma_device PUBLIC rgbdvio::rgbdvio ${OpenCV_LIBS})
target_compile_options(wroma_device PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic>
                                            $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra -Wpedantic -std=c99>)

# Speech through espeak-ng when its development files are there; a text log otherwise.
option(WROMA_WITH_ESPEAK_NG "Speak through espeak-ng when it is installed" ON)
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND AND WROMA_WITH_ESPEAK_NG)
  pkg_check_modules(ESPEAK_NG QUIET IMPORTED_TARGET espeak-ng)
endif()
if(ESPEAK_NG_FOUND)
  message(STATUS "wroma_device: speech through espeak-ng ${ESPEAK_NG_VERSION}")
  target_link_libraries(wroma_device PRIVATE PkgConfig::ESPEAK_NG)
  target_compile_definitions(wroma_device PUBLIC WROMA_HAVE_ESPEAK_NG=1)
else()
  message(STATUS "wroma_device: espeak-ng not found, speech falls back to a text log")
endif()

# The trial uses the simulated detector's model, which lives in wroma_detection.
if(NOT TARGET wroma_detection)
  message(FATAL_ERROR "wroma_device needs the target wroma_detection (examples/wearable/detection)")
endif()
target_link_libraries(wroma_device PUBLIC wroma_detection)

if(WROMA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB WROMA_DEVICE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
  # One program, one unity translation unit: each file alone parsed the same headers again.
  add_executable(wroma_device_tests ${WROMA_DEVICE_TESTS})
  set_target_properties(wroma_device_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  target_link_libraries(wroma_device_tests PRIVATE wroma_device GTest::gtest_main)
  target_compile_definitions(wroma_device_tests PRIVATE WROMA_ARDUINO_DIR="${WROMA_ARDUINO_DIR}")
  gtest_discover_tests(wroma_device_tests DISCOVERY_TIMEOUT 60)

  # The sketch itself, cross-compiled for the Bluno Nano when Debian's AVR toolchain is there.
  find_program(WROMA_AVR_GCC avr-gcc)
  if(WROMA_AVR_GCC AND EXISTS /usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h)
    add_test(NAME wroma_arduino_sketch_builds_for_atmega328p
             COMMAND sh ${WROMA_ARDUINO_DIR}/build_with_avr_gcc.sh ${CMAKE_CURRENT_BINARY_DIR}/avr)
  endif()
endif()
