# SPDX-License-Identifier: MIT
# ctest: settle_box's command line (bench/README.md). A small dump in the anchor's format, run
# as is and with --tile: one output line each, the tiled bed 4 x the particles; a bad option
# gives status 2. Run as: cmake -DSETTLE_BOX=<exe> -DWORK=<dir> -P settle_box_cli.cmake
file(MAKE_DIRECTORY "${WORK}")
set(dump "${WORK}/bed.txt")
# 3 x 3 spheres of radius 0.5 mm resting on z = 0 in a 4 mm box, slightly apart; the corner ones
# 0.1 mm off the side walls, so mirrored copies at the seams stay 0.2 mm apart
set(text "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n9\nITEM: BOX BOUNDS ff ff ff\n0 0.004\n0 0.004\n0 0.004\nITEM: ATOMS id x y z vx vy vz radius\n")
set(id 1)
foreach(x 0.0006 0.0018 0.0030)
  foreach(y 0.0006 0.0018 0.0030)
    string(APPEND text "${id} ${x} ${y} 0.0005 0 0 0 0.0005\n")
    math(EXPR id "${id} + 1")
  endforeach()
endforeach()
file(WRITE "${dump}" "${text}")

foreach(mode plain tile)
  set(extra "")
  set(expect 9)
  if(mode STREQUAL "tile")
    set(extra --tile)
    set(expect 36)
  endif()
  execute_process(COMMAND "${SETTLE_BOX}" --data "${dump}" --steps 20 --threads 1 ${extra}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "settle_box (${mode}) failed with ${rc}: ${err}")
  endif()
  if(NOT out MATCHES "^particles=${expect} steps=20 threads=1 us_per_particle_step=[0-9.]+ coordination=[0-9.]+\n$")
    message(FATAL_ERROR "settle_box (${mode}): unexpected output '${out}'")
  endif()
endforeach()

execute_process(COMMAND "${SETTLE_BOX}" --data "${dump}" --no-such-option
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "usage: settle_box")
  message(FATAL_ERROR "settle_box with a bad option: status ${rc}, '${err}' (expected 2 and the usage)")
endif()
