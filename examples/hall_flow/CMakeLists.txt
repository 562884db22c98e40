# examples/hall_flow: the virtual Hall flow meter. nlohmann-json and CLI11 are dependencies of
# this example only, never of the granule library.
find_package(nlohmann_json 3 QUIET)
find_package(CLI11 QUIET)
if(NOT nlohmann_json_FOUND OR NOT CLI11_FOUND)
  message(STATUS "hall_flow: nlohmann_json or CLI11 not found (Debian nlohmann-json3-dev, libcli11-dev): skipped")
  return()
endif()

add_executable(hall_flow main.cpp)
target_link_libraries(hall_flow PRIVATE granule::granule granule_project_options
                      nlohmann_json::nlohmann_json CLI11::CLI11)
target_compile_definitions(hall_flow PRIVATE HALL_FLOW_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                           HALL_FLOW_SCRIPTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scripts")
granule_enable_warnings(hall_flow)

if(GRANULE_BUILD_TESTS)
  find_package(doctest QUIET)
  if(doctest_FOUND)
    # the example's unit tests (tests/*.cpp): one doctest executable, one ctest entry per file
    # (doctest's --source-file filter); an entry that runs no test case fails
    add_executable(hall_flow_tests tests/main.cpp tests/test_case_file.cpp tests/test_psd.cpp
                   tests/test_run_state.cpp tests/test_robustness.cpp tests/test_eta.cpp
                   tests/test_results.cpp)
    target_link_libraries(hall_flow_tests PRIVATE doctest::doctest granule::granule
                          nlohmann_json::nlohmann_json granule_project_options)
    target_compile_features(hall_flow_tests PRIVATE cxx_std_20)
    granule_enable_warnings(hall_flow_tests)
    foreach(_t "case_file|case file parsing and validation"
               "psd|size distribution and generated cloud: split log-normal, equal-volume classes, sampling, the default cloud bit for bit"
               "run_state|run state: checkpoint serialisation round trip"
               "robustness|hostile input: file limits, nesting depth, key ranges, failed analyses, checkpoint binding and state checks"
               "eta|progress ETA: no estimate before the rate window fills, constant and changing rates"
               "results|results: reasons of null values, warnings of unphysical angles and poor fits, the Hall value without a bulk density")
      string(REPLACE "|" ";" _t "${_t}")
      list(GET _t 0 _file)
      list(GET _t 1 _name)
      add_test(NAME "hall_flow: ${_name}" COMMAND hall_flow_tests --source-file=*test_${_file}.cpp)
      set_tests_properties("hall_flow: ${_name}" PROPERTIES FAIL_REGULAR_EXPRESSION "test cases: +0 ")
    endforeach()
  endif()
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_FOUND)
    add_test(NAME "hall_flow: bad input gives status 2 and a one-line message"
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_cli.py
                     $<TARGET_FILE:hall_flow> ${CMAKE_CURRENT_BINARY_DIR}/cli_test_out)
  endif()
  if(Python3_FOUND)
    # the sweep runs its cells in parallel processes (2 tiny cells, 2 jobs) and collects sweep.csv
    add_test(NAME "hall_flow: calibration sweep in parallel processes"
             COMMAND ${CMAKE_COMMAND} -E env ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/calibrate.py
                     sweep --exe $<TARGET_FILE:hall_flow> --preset default --out ${CMAKE_CURRENT_BINARY_DIR}/sweep_test
                     --sliding 0.3,0.5 --rolling 0.5 --jobs 2 --no-plot --set particles=200 --set stop_at_s=0.005 --fresh)
    set_tests_properties("hall_flow: calibration sweep in parallel processes" PROPERTIES
                         PASS_REGULAR_EXPRESSION "wrote .*sweep.csv" FAIL_REGULAR_EXPRESSION "failed")
  endif()
  # the triangle-mesh funnel and plug (the anchor's STL files) in place of the analytic walls
  add_test(NAME "hall_flow: geometry=stl runs the anchor's STL funnel"
           COMMAND hall_flow --preset liggghts-hall-small --out ${CMAKE_CURRENT_BINARY_DIR}/stl_test
                   --set geometry=stl --set stop_at_s=0.004 --set progress_every_s=0 --set vtk_every_s=0)
  set_tests_properties("hall_flow: geometry=stl runs the anchor's STL funnel" PROPERTIES
                       PASS_REGULAR_EXPRESSION "particles +12000" TIMEOUT 600)
  # the EPSD rolling law instead of CDT (the calibration sweep takes --set rolling_model=epsd)
  add_test(NAME "hall_flow: rolling_model=epsd runs"
           COMMAND hall_flow --preset default --out ${CMAKE_CURRENT_BINARY_DIR}/epsd_test
                   --set particles=300 --set rolling_model=epsd --set stop_at_s=0.01
                   --set progress_every_s=0 --set vtk_every_s=0)
  set_tests_properties("hall_flow: rolling_model=epsd runs" PROPERTIES
                       PASS_REGULAR_EXPRESSION "rolling 0.5 \\(epsd\\)" TIMEOUT 600)
  # the run's own plots: a failing plot reported without failing the run, a missing Python or
  # matplotlib named with the commands to make them later, --no-plots, the real plots when
  # /usr/bin/python3 has matplotlib
  if(Python3_FOUND)
    add_test(NAME "hall_flow: plots made, skipped or failed without failing the run"
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_plots.py
                     $<TARGET_FILE:hall_flow> ${CMAKE_CURRENT_BINARY_DIR}/plots_test)
    set_tests_properties("hall_flow: plots made, skipped or failed without failing the run" PROPERTIES
                         TIMEOUT 900)
  endif()
  # checkpoint/restart: stopped twice, killed once, resumed: byte-identical end state
  add_test(NAME "hall_flow: stop, kill and resume give byte-identical outputs"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_restart.sh
                   $<TARGET_FILE:hall_flow> ${CMAKE_CURRENT_BINARY_DIR}/restart_test)
  set_tests_properties("hall_flow: stop, kill and resume give byte-identical outputs" PROPERTIES
                       PASS_REGULAR_EXPRESSION "restart: byte-identical" TIMEOUT 600)
  # ParaView output read back by the real VTK reader (Debian python3-vtk9 under /usr/bin/python3);
  # skipped (status 77) when vtk is not importable.
  set(_vtk_out ${CMAKE_CURRENT_BINARY_DIR}/vtk_test_out)
  add_test(NAME "hall_flow: small run for the VTK read-back"
           COMMAND hall_flow --preset default --out ${_vtk_out} --set particles=400
                   --set stop_at_s=0.02 --set vtk_every_s=0.005 --set progress_every_s=0)
  set_tests_properties("hall_flow: small run for the VTK read-back" PROPERTIES FIXTURES_SETUP hall_vtk)
  foreach(fmt binary ascii)
    if(fmt STREQUAL ascii)
      add_test(NAME "hall_flow: small ascii run for the VTK read-back"
               COMMAND hall_flow --preset default --out ${_vtk_out}_ascii --set particles=200
                       --set stop_at_s=0.01 --set vtk_every_s=0.005 --set progress_every_s=0 --set vtk_format=ascii)
      set_tests_properties("hall_flow: small ascii run for the VTK read-back" PROPERTIES FIXTURES_SETUP hall_vtk_ascii)
      set(_dir ${_vtk_out}_ascii)
      set(_fix hall_vtk_ascii)
    else()
      set(_dir ${_vtk_out})
      set(_fix hall_vtk)
    endif()
    add_test(NAME "hall_flow: VTK reader reads the ${fmt} snapshots"
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_vtk.py ${_dir})
    set_tests_properties("hall_flow: VTK reader reads the ${fmt} snapshots" PROPERTIES
                         FIXTURES_REQUIRED ${_fix} SKIP_RETURN_CODE 77)
  endforeach()
endif()
