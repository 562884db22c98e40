# Broken user laws must not compile, and the compiler must print the library's own sentence.
# Each program is an EXCLUDE_FROM_ALL target; its test builds it and matches the message.
# (PASS_REGULAR_EXPRESSION alone decides; WILL_FAIL would invert it.)
set(_cases
  "no_params|a NormalLaw needs `struct Params`"
  "wrong_return|a NormalLaw needs `NormalForce<double> force"
  "bad_tangential|a TangentialLaw needs `TangentialForce<double> force"
  "bad_integrator|an Integrator needs `void before_force"
  "not_batched|the rolling law keeps a History that is not a template on the number type"
  "history_not_storable|one holding heap data .std::vector, pointers. needs its own")
foreach(entry ${_cases})
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 regex)
  add_executable(compile_fail_${name} EXCLUDE_FROM_ALL ${name}.cpp)
  target_link_libraries(compile_fail_${name} PRIVATE granule::granule)
  string(REPLACE "`" "." regex "${regex}")
  add_test(NAME "compile_fail: ${name}"
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target compile_fail_${name})
  set_tests_properties("compile_fail: ${name}" PROPERTIES
    PASS_REGULAR_EXPRESSION "${regex}" LABELS compile_fail TIMEOUT 300
    RESOURCE_LOCK granule_build_tree)
endforeach()
