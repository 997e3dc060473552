find_package(GTest REQUIRED)
include(GoogleTest)

# The test files are built as a few programs, each one unity translation unit: a file alone
# parsed gtest, Eigen, Ceres and OpenCV and instantiated the header-only core's code again,
# which was most of the suite's compile time. A group holds files that test one part and
# include the same headers; a new test_*.cpp goes into one of them (configure stops otherwise).
set(RGBDVIO_TEST_GROUPS
  "test_window: test_window_init test_window_landmarks test_window_problem test_window_state"
  "test_factors: test_factors test_factors_standalone test_jacobian_check"
  "test_core: test_geometry test_pinhole_camera test_preintegration test_init test_hpnp test_image_stillness"
  "test_estimator: test_estimator test_estimator_options test_estimator_run test_fuzz_regressions test_keyframe_map test_calibration"
  "test_frontend: test_frontend test_frontend_euroc test_shi_tomasi_detector"
  "test_sim: test_sim_motion test_sim_render test_sim_sequence test_sim_real_camera test_sim_dataset test_recording_converter test_png_encoder test_huffman_deflate"
  "test_io: test_datasets test_rosbag_dataset test_prefetching_reader test_event_fanout test_fault_injection test_image_message test_eval test_eval_peers test_html_viewer")
file(GLOB RGBDVIO_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
set(test_targets)
foreach(group ${RGBDVIO_TEST_GROUPS})
  string(REGEX REPLACE ":.*" "" program "${group}")
  string(REGEX REPLACE "^[^:]*: *" "" members "${group}")
  separate_arguments(members)
  set(sources)
  foreach(m ${members})
    set(src ${CMAKE_CURRENT_SOURCE_DIR}/${m}.cpp)
    if(NOT EXISTS ${src})
      message(FATAL_ERROR "tests/CMakeLists.txt: ${m}.cpp of the group ${program} does not exist")
    endif()
    list(APPEND sources ${src})
    list(REMOVE_ITEM RGBDVIO_TEST_SOURCES ${src})
  endforeach()
  add_executable(${program} ${sources})
  set_target_properties(${program} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  rgbdvio_set_warnings(${program})
  list(APPEND test_targets ${program})
endforeach()
if(RGBDVIO_TEST_SOURCES)
  message(FATAL_ERROR "tests/CMakeLists.txt: add ${RGBDVIO_TEST_SOURCES} to one of RGBDVIO_TEST_GROUPS")
endif()

# Tests may read ../shared (real data beside the project); they skip with a message without it.
get_filename_component(RGBDVIO_SHARED_DIR ${PROJECT_SOURCE_DIR}/../shared ABSOLUTE)
foreach(t ${test_targets})
  target_link_libraries(${t} PRIVATE rgbdvio GTest::gtest GTest::gtest_main GTest::gmock)
  if(TARGET rgbdvio_simlib)
    target_link_libraries(${t} PRIVATE rgbdvio_simlib)
  endif()
  target_include_directories(${t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(t STREQUAL "test_sim")
    target_link_libraries(${t} PRIVATE ZLIB::ZLIB)  # test_huffman_deflate inflates the coder's output
  endif()
  target_compile_definitions(${t} PRIVATE
    RGBDVIO_SHARED_DIR="${RGBDVIO_SHARED_DIR}"
    RGBDVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    RGBDVIO_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    RGBDVIO_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  # COST: ctest starts the costliest tests first, so that on a fresh build (no timing history)
  # the long ones do not end up last on one core; the estimator's tests take 5-50 s each.
  set(cost 0)
  if(t STREQUAL "test_estimator")
    set(cost 15)
  endif()
  gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 COST ${cost})
endforeach()
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# The installed CMake package works for a user project: install into a scratch prefix,
# configure and build tests/consumer against it with find_package(rgbdvio 0.1), run it.
add_test(NAME consumer_package_builds_and_runs
         COMMAND ${CMAKE_COMMAND}
                 -DBUILD_DIR=${PROJECT_BINARY_DIR}
                 -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
                 -DCUSTOM_WINDOW_SOURCE=${PROJECT_SOURCE_DIR}/examples/custom_window/custom_window.cpp
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
# Not serial: it installs from the build tree and builds into its own folder, so it can share the
# machine with the other tests (its build is two files, one core each).
set_tests_properties(consumer_package_builds_and_runs PROPERTIES TIMEOUT 900 COST 80)

# docs/options.md is the option table's Markdown (rgbdvio_options --markdown): it cannot drift.
if(TARGET rgbdvio_options)
  add_test(NAME estimator_options_doc_matches_the_option_table
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:rgbdvio_options>
                   -DEXPECTED=${PROJECT_SOURCE_DIR}/docs/options.md
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tmp/options.md
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/options_doc_test.cmake)
endif()

# rgbdvio_run on a sequence simulated in memory (DATASET sim:NAME), and its error for a name
# that is not a built-in trajectory.
if(TARGET rgbdvio_run)
  add_test(NAME rgbdvio_run_estimates_a_sequence_simulated_in_memory
           COMMAND rgbdvio_run sim:handheld_loop --sim-duration 5 --sim-seed 3 --quiet
                   --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/sim_in_memory.tum)
  set_tests_properties(rgbdvio_run_estimates_a_sequence_simulated_in_memory PROPERTIES
                       PASS_REGULAR_EXPRESSION "frames 150, .*resets 0.*ATE rmse +0\\.0[0-4]" TIMEOUT 300)
  # The real-camera profile's seed 23 (an untold 1° extrinsic rotation and 10 ms time offset):
  # the alignment's scale check allows for the calibration's uncertainty and the first attempt
  # initializes; without the allowance every attempt fails the scale check (docs/initialization.md).
  # The solver's wall-clock cap is lifted so that a loaded machine cannot change the attempts.
  add_test(NAME rgbdvio_run_initializes_the_real_camera_profile_despite_its_calibration_errors
           COMMAND rgbdvio_run sim:${PROJECT_SOURCE_DIR}/benchmarks/sim_configs/real_camera.yaml --sim-duration 20
                   --sim-seed 23 --max-frames 75 --quiet --set max_solver_time_s=1000
                   --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/rc23.tum)
  set_tests_properties(rgbdvio_run_initializes_the_real_camera_profile_despite_its_calibration_errors PROPERTIES
                       PASS_REGULAR_EXPRESSION "time to initialize 2\\.00 s \\(1 attempts\\)" TIMEOUT 300)
  add_test(NAME rgbdvio_run_real_camera_profile_fails_the_scale_check_without_the_calibration_allowance
           COMMAND rgbdvio_run sim:${PROJECT_SOURCE_DIR}/benchmarks/sim_configs/real_camera.yaml --sim-duration 20
                   --sim-seed 23 --max-frames 75 --verbose --set max_solver_time_s=1000 --set init_scale_check_rotation_std_deg=0
                   --set init_scale_check_time_offset_std_s=0 --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/rc23_strict.tum)
  set_tests_properties(rgbdvio_run_real_camera_profile_fails_the_scale_check_without_the_calibration_allowance
                       PROPERTIES PASS_REGULAR_EXPRESSION "free scale estimate 0\\.7[0-9]*.*time to initialize never"
                       TIMEOUT 300)
  add_test(NAME rgbdvio_run_names_an_unknown_simulated_trajectory
           COMMAND rgbdvio_run sim:no_such_walk --quiet --out ${CMAKE_CURRENT_BINARY_DIR}/tmp/unused.tum)
  set_tests_properties(rgbdvio_run_names_an_unknown_simulated_trajectory PROPERTIES
                       PASS_REGULAR_EXPRESSION "unknown built-in trajectory 'no_such_walk'")
  # --batch: several runs over one reading give the single runs' trajectories.
  add_test(NAME rgbdvio_run_batch_matches_single_runs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rgbdvio_run_batch_test.sh $<TARGET_FILE:rgbdvio_run>
                   ${CMAKE_CURRENT_BINARY_DIR}/tmp/run_batch)
  set_tests_properties(rgbdvio_run_batch_matches_single_runs PROPERTIES
                       PASS_REGULAR_EXPRESSION "batch runs match the single runs" TIMEOUT 300)
  # --states: the full state (biases too) beside the trajectory.
  if(TARGET rgbdvio_sim)
    add_test(NAME rgbdvio_run_writes_the_full_states
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rgbdvio_run_states_test.sh $<TARGET_FILE:rgbdvio_run>
                     $<TARGET_FILE:rgbdvio_sim> ${CMAKE_CURRENT_BINARY_DIR}/tmp/run_states)
    set_tests_properties(rgbdvio_run_writes_the_full_states PROPERTIES
                         PASS_REGULAR_EXPRESSION "states match the trajectory" TIMEOUT 300)
  endif()
endif()

# rgbdvio_eval with several estimates: known ATEs in the --markdown table, label mismatch,
# a bad estimate kept in the table, the comparison figure, and the single-estimate output
# unchanged.
if(TARGET rgbdvio_eval)
  add_test(NAME rgbdvio_eval_scores_several_estimates
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rgbdvio_eval_multi_test.sh $<TARGET_FILE:rgbdvio_eval>
                   ${CMAKE_CURRENT_BINARY_DIR}/tmp/eval_multi
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/eval_multi/single_expected.txt)
  set_tests_properties(rgbdvio_eval_scores_several_estimates PROPERTIES
                       PASS_REGULAR_EXPRESSION "multi-estimate evaluation works" TIMEOUT 120)
endif()

# README.md: its API example is the marked region of examples/quickstart/quickstart.cpp, which
# builds with the project and runs here on a 5 s simulated walk; its results table is the one
# benchmarks/readme_results.py makes from docs/results.json.
find_program(RGBDVIO_README_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(RGBDVIO_README_PYTHON)
  add_test(NAME readme_example_is_the_quickstart_source
           COMMAND ${RGBDVIO_README_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readme_example_test.py
                   ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR})
  set_tests_properties(readme_example_is_the_quickstart_source PROPERTIES
                       PASS_REGULAR_EXPRESSION "README.md's example is examples/quickstart/quickstart.cpp")
  add_test(NAME readme_results_table_matches_results_json
           COMMAND ${RGBDVIO_README_PYTHON} ${PROJECT_SOURCE_DIR}/benchmarks/readme_results.py --check)
endif()
if(TARGET rgbdvio_quickstart AND TARGET rgbdvio_sim)
  set(quickstart_dir ${CMAKE_CURRENT_BINARY_DIR}/tmp/quickstart)
  add_test(NAME quickstart_example_runs_on_a_simulated_sequence
           COMMAND bash -c "$1 --out $3 --duration 5 --quiet && $2 $3 $3/estimate.tum" quickstart
                   $<TARGET_FILE:rgbdvio_sim> $<TARGET_FILE:rgbdvio_quickstart> ${quickstart_dir})
  # 0.05 m: the full mode scores ~0.002 m on this walk; a broken loop (wrong clock, no IMU) scores
  # metres or gets no pose.
  set_tests_properties(quickstart_example_runs_on_a_simulated_sequence PROPERTIES
                       PASS_REGULAR_EXPRESSION "ATE rmse 0\\.0[0-4][0-9]* m over [0-9]+ poses.*resets 0"
                       TIMEOUT 300)
endif()

# The Python module's tests (pytest through ctest, names python_*), when the module is built.
if(TARGET rgbdvio_python)
  add_subdirectory(python)
endif()

# The HTML viewer (--html of rgbdvio_eval and rgbdvio_run) in headless Chromium: one test writes
# the pages, the others load them (console errors, the trajectories' pixels and colours, the
# slider, a run's frames and map). They skip without chromium and chromedriver.
find_program(RGBDVIO_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(RGBDVIO_SYSTEM_PYTHON AND TARGET rgbdvio_eval AND TARGET rgbdvio_run)
  set(viewer_dir ${CMAKE_CURRENT_BINARY_DIR}/tmp/viewer)
  add_test(NAME viewer_pages_are_written
           COMMAND ${RGBDVIO_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.py pages ${viewer_dir}
                   $<TARGET_FILE:rgbdvio_eval> $<TARGET_FILE:rgbdvio_run>)
  set_tests_properties(viewer_pages_are_written PROPERTIES FIXTURES_SETUP viewer_pages TIMEOUT 120)
  foreach(check console:loads_without_console_errors trajectory:draws_the_trajectories_coloured_by_error
                slider:slider_moves_the_pose run:shows_a_runs_status_tracks_and_map)
    string(REPLACE ":" ";" check ${check})
    list(GET check 0 name)
    list(GET check 1 what)
    add_test(NAME viewer_${what} COMMAND ${RGBDVIO_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.py
                                         ${name} ${viewer_dir})
    set_tests_properties(viewer_${what} PROPERTIES FIXTURES_REQUIRED viewer_pages SKIP_RETURN_CODE 77 TIMEOUT 150
                         RESOURCE_LOCK rgbdvio_viewer_browser)  # one browser at a time: it is heavy
  endforeach()
endif()
