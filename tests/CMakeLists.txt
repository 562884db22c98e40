# Tests: few executables (a 2-core CI), each from many files sharing one doctest main.
#   granule_unit        formulas, geometry, containers, searches (fast)
#   granule_validation  physics against analytic theory (Chung & Ooi 2011, Hertz, impulse theory)
#   granule_extension   user-defined policies written outside include/
# plus layers/ (no header includes a higher layer; the umbrella header includes every one),
# setup/ (the set-up script), compile_fail/ (broken user laws must fail
# with the library's message) and package/ (install + find_package consumer). Tests are optimised with asserts on: physics runs under an
# unoptimised Eigen would be slow.
find_package(doctest REQUIRED)
include(${doctest_DIR}/doctest.cmake)

add_library(granule_test_main STATIC support/doctest_main.cpp)
target_link_libraries(granule_test_main PUBLIC doctest::doctest granule::granule granule_project_options)
target_include_directories(granule_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(granule_test_main PUBLIC -UNDEBUG)
# reference inputs kept in the repository (the hall-small LIGGGHTS reference case's cloud and STL
# files; tests/data: LIGGGHTS runs the tests compare with, each folder with its README)
target_compile_definitions(granule_test_main PUBLIC
  GRANULE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/examples/hall_flow/data"
  GRANULE_TEST_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# LIGGGHTS files (test_liggghts_io): the settle-box LIGGGHTS 3.8 dumps and data file
# (bench/data/settle-box.tar.xz, unpacked here at configure time) and the LIGGGHTS round-trip
# fixtures (tests/data/liggghts/README.md)
set(_settle_box_test_dir "${CMAKE_CURRENT_BINARY_DIR}/settle-box")
if(NOT EXISTS "${_settle_box_test_dir}/box50000_settled.txt")
  file(ARCHIVE_EXTRACT INPUT "${PROJECT_SOURCE_DIR}/bench/data/settle-box.tar.xz"
       DESTINATION "${_settle_box_test_dir}"
       PATTERNS box10000_settled.txt box50000_settled.txt box10000.data)
endif()
target_compile_definitions(granule_test_main PUBLIC
  GRANULE_SETTLE_BOX_DIR="${_settle_box_test_dir}"
  GRANULE_LIGGGHTS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data/liggghts")

# GRANULE_UNITY_TESTS: a target's files compiled in batches, one translation unit each, sized
# so that a target is an even number of batches (two compile jobs on a 2-core CI). Each test file
# instantiates the same Simulation<...> types; a batch parses the headers and optimises those
# instantiations once instead of four times (four unit files: 68 s as one unit against 118 s
# as four on a 2-core CI machine). The files must then not clash: helpers of a file live in
# an anonymous namespace under names no other file uses.
function(granule_test_batches target files_per_batch)
  if(GRANULE_UNITY_TESTS)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${files_per_batch})
  endif()
endfunction()

set(_batch_unit 5)        # 28 files: 6 batches
set(_batch_validation 6)  # 11 files: 2
set(_batch_extension 3)   # 5 files: 2
foreach(suite unit validation extension)
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*.cpp)
  if(_sources)
    add_executable(granule_${suite} ${_sources})
    target_link_libraries(granule_${suite} PRIVATE granule_test_main)
    granule_enable_warnings(granule_${suite})
    granule_test_batches(granule_${suite} ${_batch_${suite}})
    doctest_discover_tests(granule_${suite} TEST_PREFIX "${suite}: "
      PROPERTIES LABELS ${suite} TIMEOUT 600)
  endif()
endforeach()

# The sanitizer build (.ci/sanitize.sh) runs this subset of the unit tests under ASan + UBSan:
# every file includes <granule/granule.hpp> (so every header is compiled), and these exercise
# the memory-heavy paths: stores, searches, checkpoints, meshes, STL, fast kernels, walls.
set(GRANULE_SANITIZE_TESTS test_reliability test_checkpoint test_contact_store test_neighbour
    test_mesh test_stl test_fast_paths test_walls test_field test_simulation_api test_batched_laws)
set(_san_sources)
foreach(t ${GRANULE_SANITIZE_TESTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${t}.cpp)
    list(APPEND _san_sources ${CMAKE_CURRENT_SOURCE_DIR}/unit/${t}.cpp)
  endif()
endforeach()
add_executable(granule_sanitize EXCLUDE_FROM_ALL ${_san_sources})
target_link_libraries(granule_sanitize PRIVATE granule_test_main)
granule_test_batches(granule_sanitize 6)

# The native build (.ci/native-fast-paths.sh, -march=native) compiles only what exercises the
# ISA-specific paths (AVX-512 narrow phase, gathers, state transposes, transposed accumulation,
# divider-free roots): these unit files and the whole extension suite (user laws batched).
set(GRANULE_NATIVE_TESTS test_batched_laws test_checkpoint test_contact_store test_fast_math
    test_fast_paths test_near_list test_neighbour test_parallel)
set(_native_sources)
foreach(t ${GRANULE_NATIVE_TESTS})
  list(APPEND _native_sources ${CMAKE_CURRENT_SOURCE_DIR}/unit/${t}.cpp)
endforeach()
file(GLOB _extension_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/extension/*.cpp)
add_executable(granule_native EXCLUDE_FROM_ALL ${_native_sources} ${_extension_sources})
target_link_libraries(granule_native PRIVATE granule_test_main)
granule_test_batches(granule_native 7)

# The AVX2 paths on a machine whose native build is AVX-512 (.ci/native-fast-paths.sh builds
# this with -march=x86-64-v3): 4-wide batches and AVX2 hardware gathers in the batched kernels,
# the fast roots, the history gathers and scatters. Two batches: [laws, roots], [fast paths].
set(GRANULE_AVX2_TESTS test_batched_laws test_fast_math test_fast_paths)
set(_avx2_sources)
foreach(t ${GRANULE_AVX2_TESTS})
  list(APPEND _avx2_sources ${CMAKE_CURRENT_SOURCE_DIR}/unit/${t}.cpp)
endforeach()
add_executable(granule_avx2 EXCLUDE_FROM_ALL ${_avx2_sources})
target_link_libraries(granule_avx2 PRIVATE granule_test_main)
granule_test_batches(granule_avx2 2)

# The headers' layers (tests/layers/check_layers.py): no header includes a higher layer.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME "layers: no upward includes"
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.py
                   ${PROJECT_SOURCE_DIR}/include)
  set_tests_properties("layers: no upward includes" PROPERTIES LABELS unit)
endif()

# The README's quick start is examples/quickstart.cpp verbatim; the documents' links resolve
# (tests/docs).
if(Python3_Interpreter_FOUND)
  add_test(NAME "docs: README quick start and links"
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_readme.py ${PROJECT_SOURCE_DIR})
  set_tests_properties("docs: README quick start and links" PROPERTIES LABELS unit)
endif()

# The set-up script checks capabilities and never removes a package (tests/setup).
add_test(NAME "setup: install-deps checks capabilities, never removes"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/setup/check_install_deps.sh ${PROJECT_SOURCE_DIR})
set_tests_properties("setup: install-deps checks capabilities, never removes" PROPERTIES LABELS unit)

add_subdirectory(compile_fail)
add_subdirectory(package)
