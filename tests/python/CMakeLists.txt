# The Python module's tests: one pytest file per ctest test, run with the module's interpreter
# and the module from the build tree. python_simulate_writes_a_sequence writes the short
# sequence the others read (a ctest fixture; each file simulates it itself when run alone).
set(RGBDVIO_PY_TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp)
file(MAKE_DIRECTORY ${RGBDVIO_PY_TMP})
set(RGBDVIO_PY_ENV
    "PYTHONPATH=${RGBDVIO_PYTHON_MODULE_DIR}"
    "PYTHONDONTWRITEBYTECODE=1"
    "RGBDVIO_BIN_DIR=${PROJECT_BINARY_DIR}/bin"
    "RGBDVIO_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    "RGBDVIO_BUILD_DIR=${PROJECT_BINARY_DIR}"
    "RGBDVIO_PY_TMP=${RGBDVIO_PY_TMP}")

function(rgbdvio_add_pytest name file)
  add_test(NAME ${name}
           COMMAND ${RGBDVIO_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider --rootdir ${CMAKE_CURRENT_SOURCE_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/${file}
           WORKING_DIRECTORY ${RGBDVIO_PY_TMP})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${RGBDVIO_PY_ENV}" TIMEOUT 300 ${ARGN})
endfunction()

rgbdvio_add_pytest(python_stubs_match_the_module test_stubs.py)
rgbdvio_add_pytest(python_camera_preintegration_and_hpnp test_geometry.py)
rgbdvio_add_pytest(python_docs_example_runs test_docs.py COST 17)
# The rest compare with the command-line tools on a simulated sequence.
if(TARGET rgbdvio_simlib AND TARGET rgbdvio_run AND TARGET rgbdvio_sim AND TARGET rgbdvio_eval)
  rgbdvio_add_pytest(python_simulate_writes_a_sequence test_simulate.py FIXTURES_SETUP python_sequence COST 20)
  rgbdvio_add_pytest(python_datasets_give_frames_without_copies test_datasets.py FIXTURES_REQUIRED python_sequence)
  rgbdvio_add_pytest(python_estimator_matches_a_whole_run test_estimator.py FIXTURES_REQUIRED python_sequence)
  rgbdvio_add_pytest(python_run_matches_rgbdvio_run test_run.py FIXTURES_REQUIRED python_sequence COST 17)
  rgbdvio_add_pytest(python_evaluate_matches_rgbdvio_eval test_evaluate.py FIXTURES_REQUIRED python_sequence)
  rgbdvio_add_pytest(python_diagnostic_scripts test_diagnostics.py FIXTURES_REQUIRED python_sequence)
endif()
