find_package(benchmark REQUIRED)
file(GLOB RGBDVIO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
rgbdvio_add_programs(bench_targets "" ${RGBDVIO_BENCH_SOURCES})
foreach(t ${bench_targets})
  target_link_libraries(${t} PRIVATE rgbdvio benchmark::benchmark)
  if(TARGET rgbdvio_simlib)
    target_link_libraries(${t} PRIVATE rgbdvio_simlib)
  endif()
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endforeach()

# The benchmark suite's quick subset (2 short sequences, 4 modes, 3 faults) runs with the tests:
# it proves the driver, the fault injection and every mode end to end in a few minutes. Its
# figures go to the build folder; the full suite writes docs/results.md (benchmarks/run_suite.py).
find_program(RGBDVIO_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(RGBDVIO_SYSTEM_PYTHON AND RGBDVIO_BUILD_TESTS AND RGBDVIO_BUILD_TOOLS)
  add_test(NAME benchmark_suite_quick
           COMMAND ${RGBDVIO_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/benchmarks/run_suite.py --quick
                   --build ${PROJECT_BINARY_DIR} --out-dir ${PROJECT_BINARY_DIR}/suite_quick)
  set_tests_properties(benchmark_suite_quick PROPERTIES TIMEOUT 900)
endif()
