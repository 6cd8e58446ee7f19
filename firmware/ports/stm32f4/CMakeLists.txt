# The STM32F407 board image, a separate cross build (toolchain-arm-none-eabi.cmake)
# driven by firmware/board.cmake as an ExternalProject of the host build.
#   rigboard.elf / .bin   the HIL target on the board (bxCAN, TIM5 tick)
#   rigboard_qemu.elf     the QEMU harness: the same startup, linker script,
#                         tick timer and core on netduinoplus2, no CAN
#   rigboard_ticks.elf    the QEMU harness of the whole target's tick (the host's
#                         frames made on board), for bench/board-ticks.py
# The core and generated sources are compiled unchanged; the board's settings
# reach them only through the core's own hooks (RIG_CONFIG_HEADER,
# RIG_TARGET_BUFFER_SAMPLES).
cmake_minimum_required(VERSION 3.20)
project(rigboard C)

foreach(v RIG_FIRMWARE_DIR RIG_GEN_DIR BOARD_DRIVE_SAMPLES BOARD_NODE)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "rigboard: -D${v}=... missing (built from firmware/board.cmake)")
  endif()
endforeach()
if(NOT DEFINED RIG_C_WARNINGS)
  set(RIG_C_WARNINGS -std=c99 -Wall -Wextra -Werror -pedantic)
endif()

set(BOARD_DIR ${CMAKE_CURRENT_SOURCE_DIR})
find_program(ARM_SIZE arm-none-eabi-size REQUIRED)
set(BOARD_CFLAGS ${RIG_C_WARNINGS} -O2 -g -ffunction-sections -fdata-sections
    -fno-common -ffreestanding)
set(BOARD_LDFLAGS -nostartfiles --specs=nano.specs -Wl,--gc-sections
    -T${BOARD_DIR}/stm32f407.ld -Wl,--print-memory-usage)

# The core and the generated frame code, as they are.
file(GLOB core_sources CONFIGURE_DEPENDS ${RIG_FIRMWARE_DIR}/core/*.c
     ${RIG_FIRMWARE_DIR}/generated/*.c)
add_library(rig_core_arm STATIC ${core_sources})
target_include_directories(rig_core_arm PUBLIC ${RIG_FIRMWARE_DIR}/core
                           ${RIG_FIRMWARE_DIR}/generated ${BOARD_DIR})
target_compile_definitions(rig_core_arm PUBLIC RIG_CONFIG_HEADER="board_cfg.h"
                           RIG_TARGET_BUFFER_SAMPLES=${BOARD_DRIVE_SAMPLES}u)
target_compile_options(rig_core_arm PRIVATE ${BOARD_CFLAGS})
# The frame and parameter code runs once per frame, not per tick: built for
# size (-Os after -O2 wins), so that the 32 KiB image keeps room; the tick's
# code (loop, plant, PID, ramp) stays -O2.
set_source_files_properties(${RIG_FIRMWARE_DIR}/generated/rig_can.c
                            ${RIG_FIRMWARE_DIR}/core/rig_proto.c
                            ${RIG_FIRMWARE_DIR}/core/rig_target_param.c
                            PROPERTIES COMPILE_OPTIONS -Os)

function(board_image name)
  add_executable(${name} ${ARGN} ${BOARD_DIR}/startup_stm32f4.c ${BOARD_DIR}/board_time.c)
  set_target_properties(${name} PROPERTIES SUFFIX .elf)
  target_include_directories(${name} PRIVATE ${BOARD_DIR} ${RIG_GEN_DIR})
  target_compile_options(${name} PRIVATE ${BOARD_CFLAGS})
  target_link_options(${name} PRIVATE ${BOARD_LDFLAGS} -Wl,-Map=${name}.map)
  target_link_libraries(${name} PRIVATE rig_core_arm)
  set_target_properties(${name} PROPERTIES LINK_DEPENDS ${BOARD_DIR}/stm32f407.ld)
endfunction()

board_image(rigboard ${BOARD_DIR}/main.c ${BOARD_DIR}/board.c ${BOARD_DIR}/bxcan.c)
if(NOT DEFINED BOARD_CAN_BITRATE)
  set(BOARD_CAN_BITRATE 1000000)
endif()
target_compile_definitions(rigboard PRIVATE BOARD_NODE=${BOARD_NODE}u
                           BOARD_CAN_BITRATE=${BOARD_CAN_BITRATE})
add_custom_command(TARGET rigboard POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary rigboard.elf rigboard.bin
  COMMAND ${ARM_SIZE} rigboard.elf
  VERBATIM)

# QEMU harness: needs the fixed drive (rig_board_drive.h, from qemu/drive_gen.c).
if(RIG_QEMU_HARNESS)
  board_image(rigboard_qemu ${BOARD_DIR}/qemu/qemu_main.c)
  # the whole tick handler (target, limits, loop, response frames) for
  # bench/board-ticks.py, which counts its instructions under QEMU's gdbstub
  board_image(rigboard_ticks ${BOARD_DIR}/qemu/qemu_ticks.c)
endif()
