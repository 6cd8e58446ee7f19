# HIL-target tests: CRC check value, target core with a fake port, wire<->Q
# conversion against cantools, generated-code-is-current, one DBC only, the
# C tables against the DBC, and a bounded libFuzzer run of the frame handler.
set(TT_DIR ${CMAKE_SOURCE_DIR}/tests/target)

add_test(NAME target_generated_code_is_current
         COMMAND ${TT_DIR}/check_generated.sh ${CMAKE_SOURCE_DIR})
add_test(NAME target_one_dbc_in_repo
         COMMAND sh -c "n=$(git -C ${CMAKE_SOURCE_DIR} ls-files --cached --others --exclude-standard '*.dbc' '*.DBC' | wc -l); echo \"$n DBC file(s)\"; test $n -eq 1")

function(rig_target_cmocka name)
  add_executable(${name} ${TT_DIR}/${name}.c ${ARGN})
  target_link_libraries(${name} PRIVATE rig_core ${CMOCKA_LIB})
  target_compile_options(${name} PRIVATE ${ILCRIG_C_WARNINGS})
  add_test(NAME target_${name} COMMAND ${name})
endfunction()

rig_target_cmocka(test_crc8)
# Worst-case bus load (rig_busload.h) against its stated figures.
rig_target_cmocka(test_busload)
# The safe ramp of 1..N axes (rig_ramp.h): one axis as before, N stop together.
rig_target_cmocka(test_ramp)
# The warp limit between coupled axes (rig_warp.h).
rig_target_cmocka(test_warp)
rig_target_cmocka(test_target)
target_link_libraries(test_target PRIVATE rig_params)
# The target of N coupled axes on the shipped four- and two-poster plants.
rig_target_cmocka(test_target_axes)
target_link_libraries(test_target_axes PRIVATE rig_params)
target_include_directories(test_target_axes PRIVATE ${TT_DIR})
target_compile_definitions(test_target_axes PRIVATE ILCRIG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Golden hashes of every frame the single-axis target sends in scripted
# sessions on linear.ini and default.ini (`test_target_golden --print` records them).
rig_target_cmocka(test_target_golden)
target_link_libraries(test_target_golden PRIVATE rig_params)
target_include_directories(test_target_golden PRIVATE ${TT_DIR})
target_compile_definitions(test_target_golden PRIVATE ILCRIG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# The real-time loop's timing of the Linux port (rig_rt_clock_*).
rig_target_cmocka(test_rt_clock ${CMAKE_SOURCE_DIR}/firmware/ports/linux/rig_rt.c)
target_include_directories(test_rt_clock PRIVATE ${CMAKE_SOURCE_DIR}/firmware/ports/linux)
target_compile_definitions(test_rt_clock PRIVATE _POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)

# Every protocol constant the C code and can_dbc/rig.dbc both hold: parameter
# ids, ranges (also the plant table's shared ones), frame ids, value tables,
# the protocol version; and PROTOCOL.md's PARAM_ID table.
add_executable(dump_tables ${TT_DIR}/dump_tables.c)
target_link_libraries(dump_tables PRIVATE rig_params rig_core)
target_compile_options(dump_tables PRIVATE ${ILCRIG_C_WARNINGS})
add_test(NAME target_dbc_matches_tables
         COMMAND ${RIG_VENV_PYTHON} ${TT_DIR}/check_dbc.py
                 $<TARGET_FILE:dump_tables> ${CMAKE_SOURCE_DIR}/can_dbc/rig.dbc
                 ${CMAKE_SOURCE_DIR}/can_dbc/PROTOCOL.md)

# libFuzzer run of the frame handler: clang with fuzzer+ASan+UBSan, a bounded
# number of executions here (bench/target-bench runs it longer). clang comes
# from firmware/core.cmake (RIG_CLANG); its libFuzzer runtime is a package of
# its own.
execute_process(COMMAND ${RIG_CLANG} -print-file-name=libclang_rt.fuzzer-x86_64.a
                OUTPUT_VARIABLE rig_fuzzer_rt OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT IS_ABSOLUTE "${rig_fuzzer_rt}" OR NOT EXISTS "${rig_fuzzer_rt}")
  message(FATAL_ERROR "clang's libFuzzer runtime not found: apt-get install libclang-rt-14-dev "
                      "(make setup installs it)")
endif()
set(RIG_FUZZ_FLAGS -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
file(GLOB RIG_FUZZ_SOURCES ${CMAKE_SOURCE_DIR}/firmware/core/*.c
                           ${CMAKE_SOURCE_DIR}/firmware/generated/*.c
                           ${CMAKE_SOURCE_DIR}/firmware/ports/common/*.c)
set(RIG_FUZZ_BIN ${CMAKE_BINARY_DIR}/fuzz_frames)
add_custom_command(OUTPUT ${RIG_FUZZ_BIN}
  COMMAND ${RIG_CLANG} ${RIG_FUZZ_FLAGS} -std=c99 -D_POSIX_C_SOURCE=200809L
          "-DILCRIG_SOURCE_DIR=\"${CMAKE_SOURCE_DIR}\""
          -I${CMAKE_SOURCE_DIR}/firmware/core -I${CMAKE_SOURCE_DIR}/firmware/generated
          -I${CMAKE_SOURCE_DIR}/firmware/ports/common
          ${TT_DIR}/fuzz_frames.c ${RIG_FUZZ_SOURCES} -lm -o ${RIG_FUZZ_BIN}
  DEPENDS ${TT_DIR}/fuzz_frames.c ${TT_DIR}/fake_port.h ${RIG_FUZZ_SOURCES} ${RIG_CORE_HEADERS}
          ${CMAKE_SOURCE_DIR}/hil/plants/four-poster.ini
  COMMENT "libFuzzer harness of the target frame handler"
  VERBATIM)
add_custom_target(fuzz_frames_bin ALL DEPENDS ${RIG_FUZZ_BIN})
add_test(NAME target_fuzz_frames
         COMMAND ${RIG_FUZZ_BIN} -runs=200000 -max_len=512 -seed=1 -print_final_stats=1)
