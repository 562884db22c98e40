# Examples are built against granule::granule exactly as an outside project would.
foreach(ex quickstart custom_contact insertion)
  add_executable(${ex} ${ex}.cpp)
  target_link_libraries(${ex} PRIVATE granule::granule granule_project_options)
  granule_enable_warnings(${ex})
endforeach()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hall_flow/CMakeLists.txt)
  add_subdirectory(hall_flow)
endif()
