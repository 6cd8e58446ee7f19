# tests/c/core.cmake: CMocka tests of the core blocks and
# the loop, built twice: with the strict warning set, and with ASan+UBSan
# (own copies of the core and conversion sources, -fno-sanitize-recover so any
# finding fails the test).
set(RIG_CORE_TEST_SOURCES
    ${CMAKE_SOURCE_DIR}/firmware/core/rig_fixed.c ${CMAKE_SOURCE_DIR}/firmware/core/rig_pid.c
    ${CMAKE_SOURCE_DIR}/firmware/core/rig_valve.c ${CMAKE_SOURCE_DIR}/firmware/core/rig_actuator.c
    ${CMAKE_SOURCE_DIR}/firmware/core/rig_hydraulic.c
    ${CMAKE_SOURCE_DIR}/firmware/core/rig_sensor.c ${CMAKE_SOURCE_DIR}/firmware/core/rig_limits.c
    ${CMAKE_SOURCE_DIR}/firmware/core/rig_loop.c ${CMAKE_SOURCE_DIR}/firmware/core/rig_busload.c
    ${CMAKE_SOURCE_DIR}/firmware/core/rig_specimen.c ${CMAKE_SOURCE_DIR}/firmware/core/rig_axes.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_params.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_zoh.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_hyd_phys.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_coeffs.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_specimen_coeffs.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_capacity.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_coeffs_print.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_single_axis.c
    ${CMAKE_SOURCE_DIR}/firmware/ports/common/rig_axes_coeffs.c)
set(RIG_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
foreach(t test_core_blocks test_core_loop test_golden test_hydraulic test_specimen test_axes test_axes_params test_params)
  foreach(variant "" "_asan_ubsan")
    add_executable(${t}${variant} ${CMAKE_CURRENT_LIST_DIR}/${t}.c)
    target_compile_options(${t}${variant} PRIVATE ${ILCRIG_C_WARNINGS})
    target_compile_definitions(${t}${variant} PRIVATE _DEFAULT_SOURCE
                               ILCRIG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    target_include_directories(${t}${variant} PRIVATE ${CMAKE_CURRENT_LIST_DIR})
    if(variant STREQUAL "")
      target_link_libraries(${t}${variant} PRIVATE rig_params ${CMOCKA_LIB})
    else()
      target_sources(${t}${variant} PRIVATE ${RIG_CORE_TEST_SOURCES})
      target_include_directories(${t}${variant} PRIVATE ${CMAKE_SOURCE_DIR}/firmware/core
                                 ${CMAKE_SOURCE_DIR}/firmware/generated
                                 ${CMAKE_SOURCE_DIR}/firmware/ports/common)
      target_compile_options(${t}${variant} PRIVATE ${RIG_SAN_FLAGS} -O1)
      target_link_options(${t}${variant} PRIVATE ${RIG_SAN_FLAGS})
      target_link_libraries(${t}${variant} PRIVATE ${CMOCKA_LIB} m)
    endif()
    add_test(NAME core.${t}${variant} COMMAND ${t}${variant})
  endforeach()
endforeach()

# The board build's coefficient header (rigsim --dump-coefficients) against
# the start-up conversion of the same plant file.
set(RIG_TEST_GEN ${CMAKE_BINARY_DIR}/test-gen)
set(RIG_TEST_PLANT ${CMAKE_SOURCE_DIR}/hil/plants/linear-damper.ini)
add_custom_command(OUTPUT ${RIG_TEST_GEN}/board_coeffs.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${RIG_TEST_GEN}
  COMMAND sh -c "'$<TARGET_FILE:rigsim>' --plant '${RIG_TEST_PLANT}' --dump-coefficients --name board_coeffs > '${RIG_TEST_GEN}/board_coeffs.h'"
  DEPENDS rigsim ${RIG_TEST_PLANT}
  COMMENT "tests: board_coeffs.h from rigsim --dump-coefficients"
  VERBATIM)
add_executable(test_board_header ${CMAKE_CURRENT_LIST_DIR}/test_board_header.c
                                 ${RIG_TEST_GEN}/board_coeffs.h)
target_include_directories(test_board_header PRIVATE ${RIG_TEST_GEN})
target_compile_options(test_board_header PRIVATE ${ILCRIG_C_WARNINGS})
target_link_libraries(test_board_header PRIVATE rig_params ${CMOCKA_LIB})
add_test(NAME core.board_header_is_the_conversion COMMAND test_board_header ${RIG_TEST_PLANT})

# rigsim's drive reader with one column per axis (ports/linux/rig_drive_csv.c),
# also with ASan+UBSan (its own copy of the reader; the core from rig_core).
foreach(variant "" "_asan_ubsan")
  add_executable(test_drive_csv${variant} ${CMAKE_CURRENT_LIST_DIR}/test_drive_csv.c
                                          ${CMAKE_SOURCE_DIR}/firmware/ports/linux/rig_drive_csv.c)
  target_include_directories(test_drive_csv${variant}
                             PRIVATE ${CMAKE_SOURCE_DIR}/firmware/ports/linux)
  target_compile_options(test_drive_csv${variant} PRIVATE ${ILCRIG_C_WARNINGS})
  target_compile_definitions(test_drive_csv${variant} PRIVATE _POSIX_C_SOURCE=200809L)
  target_link_libraries(test_drive_csv${variant} PRIVATE rig_params ${CMOCKA_LIB} m)
  if(NOT variant STREQUAL "")
    target_compile_options(test_drive_csv${variant} PRIVATE ${RIG_SAN_FLAGS} -O1)
    target_link_options(test_drive_csv${variant} PRIVATE ${RIG_SAN_FLAGS})
  endif()
  add_test(NAME core.test_drive_csv${variant} COMMAND test_drive_csv${variant})
endforeach()
