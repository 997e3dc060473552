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
# it proves the workflow, the fault injection and every mode end to end in a few minutes, and
# checks its report (benchmarks/suite_check.py). Its figures go to the build folder; the full
# suite writes docs/results.md (snakemake -s benchmarks/Snakefile --cores 2, docs/benchmarks.md).
# The dry run plans a 3-seed x 2-profile sweep and checks its jobs.
find_program(RGBDVIO_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(RGBDVIO_SNAKEMAKE NAMES snakemake)
if(RGBDVIO_SYSTEM_PYTHON AND RGBDVIO_SNAKEMAKE AND RGBDVIO_BUILD_TESTS AND RGBDVIO_BUILD_TOOLS)
  add_test(NAME benchmark_suite_quick
           COMMAND ${RGBDVIO_SNAKEMAKE} -s ${PROJECT_SOURCE_DIR}/benchmarks/Snakefile --cores 2
                   --config quick=1 build=${PROJECT_BINARY_DIR})
  set_tests_properties(benchmark_suite_quick PROPERTIES TIMEOUT 900 COST 70)  # started first
  add_test(NAME benchmark_workflow_dry_run
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/benchmark_workflow_dry_run_test.sh ${RGBDVIO_SNAKEMAKE}
                   ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(benchmark_workflow_dry_run PROPERTIES TIMEOUT 300)
endif()
