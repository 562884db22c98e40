cmake_minimum_required(VERSION 3.25)

# The version lives in include/granule/version.hpp only.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/include/granule/version.hpp" _granule_version_hpp)
foreach(part MAJOR MINOR PATCH)
  string(REGEX MATCH "#define GRANULE_VERSION_${part} ([0-9]+)" _ "${_granule_version_hpp}")
  set(_granule_${part} "${CMAKE_MATCH_1}")
endforeach()
project(granule VERSION ${_granule_MAJOR}.${_granule_MINOR}.${_granule_PATCH} LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GRANULE_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(GRANULE_BUILD_EXAMPLES "Build the examples" ${PROJECT_IS_TOP_LEVEL})
option(GRANULE_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(GRANULE_INSTALL "Generate the install target" ${PROJECT_IS_TOP_LEVEL})
option(GRANULE_NATIVE "Compile tests, examples and benchmarks with -march=native" OFF)
option(GRANULE_WERROR "Treat warnings as errors in the project's own targets" OFF)
option(GRANULE_UNITY_TESTS "Compile the test suites' files in batches of four (CMake unity build): a
  full build of the tests in about 0.6x the time, each test file no longer compiled alone" OFF)
option(GRANULE_OPENMP "Link OpenMP (threads in the force and integration loops) when available" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(xsimd 8 REQUIRED)
include(cmake/granuleXsimdCompat.cmake)
include(cmake/granuleWarnings.cmake)

add_library(granule INTERFACE)
add_library(granule::granule ALIAS granule)
target_include_directories(granule INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(granule INTERFACE cxx_std_20)
target_link_libraries(granule INTERFACE Eigen3::Eigen xsimd)
# OpenMP is optional: without it the headers run single-threaded.
set(GRANULE_USES_OPENMP OFF)
if(GRANULE_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    target_link_libraries(granule INTERFACE OpenMP::OpenMP_CXX)
    set(GRANULE_USES_OPENMP ON)
  endif()
endif()

# Options for the project's own executables (never put on the library target).
add_library(granule_project_options INTERFACE)
if(GRANULE_NATIVE)
  target_compile_options(granule_project_options INTERFACE -march=native)
  # g++ 12 false positive on AVX-512 _mm512_sqrt_pd (_mm512_undefined_pd's self-initialisation,
  # GCC PR 105593, fixed in 13): it would break -Werror builds of the batched kernels.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(granule_project_options INTERFACE -Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
endif()

if(GRANULE_INSTALL)
  set(_granule_cmake_dir ${CMAKE_INSTALL_DATADIR}/cmake/granule)
  install(TARGETS granule EXPORT granuleTargets)
  install(DIRECTORY include/granule DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT granuleTargets NAMESPACE granule:: DESTINATION ${_granule_cmake_dir})
  configure_package_config_file(cmake/granuleConfig.cmake.in
    ${PROJECT_BINARY_DIR}/granuleConfig.cmake INSTALL_DESTINATION ${_granule_cmake_dir})
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/granuleConfigVersion.cmake
    COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  install(FILES ${PROJECT_BINARY_DIR}/granuleConfig.cmake
    ${PROJECT_BINARY_DIR}/granuleConfigVersion.cmake cmake/granuleXsimdCompat.cmake
    DESTINATION ${_granule_cmake_dir})
  install(FILES LICENSE README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
  # the build tree is importable too (as fmt and nlohmann_json do)
  export(EXPORT granuleTargets NAMESPACE granule:: FILE ${PROJECT_BINARY_DIR}/granuleTargets.cmake)
endif()

if(GRANULE_BUILD_TESTS)
  enable_testing()  # before examples/, whose tests ctest must see too
endif()
if(GRANULE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GRANULE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(GRANULE_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "granule: Google Benchmark not found, bench/ skipped")
  endif()
endif()
