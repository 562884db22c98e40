# Benchmarks (Google Benchmark): see bench/README.md.
file(GLOB _bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${_bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE granule::granule granule_project_options benchmark::benchmark_main)
  granule_enable_warnings(${name})
endforeach()

# The settle-box case as a plain program (bench/README.md, bench/compare_liggghts.sh).
add_executable(settle_box settle_box.cpp)
target_link_libraries(settle_box PRIVATE granule::granule granule_project_options)
granule_enable_warnings(settle_box)
# the machine's memory latency and bandwidth against the working-set size (bench/README.md)
add_executable(machine_probe machine_probe.cpp)
target_link_libraries(machine_probe PRIVATE granule_project_options)
granule_enable_warnings(machine_probe)
# The settle-box reference beds (LIGGGHTS 3.8 reference run, bench/data/README.md), unpacked
# into the build tree; another folder with the same files may be given.
set(_settle_box_dir "${CMAKE_CURRENT_BINARY_DIR}/settle-box")
if(NOT EXISTS "${_settle_box_dir}/box50000_settled.txt")
  file(ARCHIVE_EXTRACT INPUT "${CMAKE_CURRENT_SOURCE_DIR}/data/settle-box.tar.xz" DESTINATION "${_settle_box_dir}")
endif()
set(GRANULE_ANCHOR_DIR "${_settle_box_dir}" CACHE PATH
    "settle-box folder (box10000_settled.txt, box50000_settled.txt; benchmarks fall back to a synthetic bed without it)")
foreach(src ${_bench_sources})
  get_filename_component(name ${src} NAME_WE)
  target_compile_definitions(${name} PRIVATE GRANULE_ANCHOR_DIR="${GRANULE_ANCHOR_DIR}")
endforeach()

# Smoke runs (ctest label "bench"): every benchmark once, briefly, so that a benchmark that no
# longer runs fails CI; the figures themselves are measured by hand (bench/README.md).
if(GRANULE_BUILD_TESTS)
  foreach(src ${_bench_sources})
    get_filename_component(name ${src} NAME_WE)
    set(_filter ".")
    if(name STREQUAL "bench_step")
      set(_filter "BM_Step(Phases)?/10000/")  # the 50k and 200k beds take long to set up
    endif()
    add_test(NAME "bench smoke: ${name}"
             COMMAND ${name} --benchmark_min_time=0.01 --benchmark_filter=${_filter})
    set_tests_properties("bench smoke: ${name}" PROPERTIES LABELS bench TIMEOUT 600)
  endforeach()
  add_test(NAME "bench: settle_box command line and --tile"
           COMMAND ${CMAKE_COMMAND} -DSETTLE_BOX=$<TARGET_FILE:settle_box>
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/settle_box_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/settle_box_cli.cmake)
  set_tests_properties("bench: settle_box command line and --tile" PROPERTIES LABELS bench TIMEOUT 120)
  add_test(NAME "bench smoke: machine_probe" COMMAND machine_probe --max-mib 1)
  set_tests_properties("bench smoke: machine_probe" PROPERTIES LABELS bench TIMEOUT 600)
endif()
