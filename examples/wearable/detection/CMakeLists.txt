# wroma_detection: the Detector interface and its implementations (NanoDet and any SSD-style
# model through cv::dnn, replayed and simulated detections), their tests and a benchmark.
set(WROMA_MODEL_DIR "/usr/local/share/rgbdvio/models" CACHE PATH
    "Where models/fetch_nanodet.sh installs nanodet.onnx ($WROMA_MODEL_DIR overrides it at run time)")
set(WROMA_TEXTURE_DIR "/usr/local/share/rgbdvio/textures" CACHE PATH
    "scikit-image's photographs (cmake/fetch_textures.sh), used by the detector tests")
set(WROMA_DARKNET_DATA_DIR "/usr/share/darknet/data" CACHE PATH "Debian darknet's sample photos")

file(GLOB WROMA_DETECTION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(wroma_detection STATIC ${WROMA_DETECTION_SOURCES})
target_include_directories(wroma_detection PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(wroma_detection PUBLIC rgbdvio::rgbdvio opencv_core opencv_imgproc opencv_imgcodecs
                                             opencv_dnn)
target_compile_definitions(wroma_detection PRIVATE WROMA_DEFAULT_MODEL_DIR="${WROMA_MODEL_DIR}")
target_compile_options(wroma_detection PRIVATE -Wall -Wextra -Wpedantic)

add_executable(wroma_bench_detector ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_detector.cpp)
target_link_libraries(wroma_bench_detector PRIVATE wroma_detection)
target_compile_options(wroma_bench_detector PRIVATE -Wall -Wextra -Wpedantic)

if(WROMA_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB WROMA_DETECTION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
  # One program, one unity translation unit: each file alone parsed the same headers again.
  add_executable(wroma_detection_tests ${WROMA_DETECTION_TESTS})
  set_target_properties(wroma_detection_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  target_link_libraries(wroma_detection_tests PRIVATE wroma_detection GTest::gtest_main)
  target_compile_options(wroma_detection_tests PRIVATE -Wall -Wextra -Wpedantic)
  target_compile_definitions(
    wroma_detection_tests PRIVATE WROMA_TEST_MODEL_DIR="${WROMA_MODEL_DIR}"
                                  WROMA_TEST_TEXTURE_DIR="${WROMA_TEXTURE_DIR}"
                                  WROMA_TEST_DARKNET_DATA_DIR="${WROMA_DARKNET_DATA_DIR}")
  gtest_discover_tests(wroma_detection_tests DISCOVERY_TIMEOUT 60)
endif()
