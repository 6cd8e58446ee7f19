# board.cmake: the STM32F407 board image, cross-built
# with arm-none-eabi-gcc as an ExternalProject (firmware/ports/stm32f4, its own
# toolchain file), so the host build keeps the host compiler.
#
# Build-time steps, in order:
#   1. rigsim --dump-coefficients (the one start-up conversion) writes the
#      board's coefficient headers into build/board-gen/ (gen_coeffs.cmake);
#   2. drive_gen writes the QEMU harness's fixed drive (header + CSV);
#   3. the cross build: build/board/rigboard.elf (.bin) and rigboard_qemu.elf.
# tests/board/board.cmake checks the images and runs the QEMU comparison.
#
# Options: RIG_BOARD_PLANT (plant file), RIG_BOARD_NODE (1..31),
# RIG_BOARD_BITRATE (500000 or 1000000).
rig_require_program(RIG_ARM_GCC gcc-arm-none-eabi arm-none-eabi-gcc)

include(ExternalProject)
# The board image carries the linear rig by default (the paper's model; its
# Ir/tick is the board's figure); board.mts850.* build the hydraulic one.
set(RIG_BOARD_PLANT ${CMAKE_SOURCE_DIR}/hil/plants/linear.ini CACHE FILEPATH
    "plant file whose coefficients the board image carries")
# A build directory configured before the default rig became the hydraulic one
# cached hil/plants/default.ini as the board's plant, by default, not by choice:
# move it to linear.ini once (a later -DRIG_BOARD_PLANT=...default.ini stays).
# (RIG_BOARD_NODE cached already: a build directory configured before, not a
# first configure with -DRIG_BOARD_PLANT=...default.ini.)
if(NOT RIG_BOARD_PLANT_SINCE_LINEAR)
  if(DEFINED CACHE{RIG_BOARD_NODE} AND
     RIG_BOARD_PLANT STREQUAL "${CMAKE_SOURCE_DIR}/hil/plants/default.ini")
    message(STATUS "board: RIG_BOARD_PLANT was the old default (default.ini, now the "
                   "hydraulic rig); set to hil/plants/linear.ini, the board's default")
    set_property(CACHE RIG_BOARD_PLANT PROPERTY VALUE ${CMAKE_SOURCE_DIR}/hil/plants/linear.ini)
  endif()
  set(RIG_BOARD_PLANT_SINCE_LINEAR ON CACHE INTERNAL "RIG_BOARD_PLANT checked for the old default")
endif()
set(RIG_BOARD_NODE 1 CACHE STRING "CAN node id of the board image (1..31)")
set(RIG_BOARD_BITRATE 1000000 CACHE STRING "CAN bit rate of the board image (500000 or 1000000)")
# Coefficient sets a RATE_HZ write may select on the board (each divides the
# 84 MHz timer clock exactly).
set(RIG_BOARD_RATES 250,500,1000,2000,2500,5000)
# Drive ring buffer of the board's target, samples: the size check counts RAM
# beyond it (tests/board/board.cmake reads this property).
set(RIG_BOARD_DRIVE_SAMPLES 2048)
set_property(GLOBAL PROPERTY RIG_BOARD_DRIVE_SAMPLES ${RIG_BOARD_DRIVE_SAMPLES})
# The QEMU harness's drive: 20 s at 1 kHz.
set(RIG_BOARD_QEMU_SAMPLES 20000)
set(RIG_BOARD_QEMU_RATE 1000)

set(board_src ${CMAKE_CURRENT_SOURCE_DIR}/ports/stm32f4)
set(board_gen ${CMAKE_BINARY_DIR}/board-gen)
set(board_bin ${CMAKE_BINARY_DIR}/board)
set_property(GLOBAL PROPERTY RIG_BOARD_BINARY_DIR ${board_bin})
set_property(GLOBAL PROPERTY RIG_BOARD_GEN_DIR ${board_gen})

add_executable(rig_board_drive_gen ${board_src}/qemu/drive_gen.c)
target_compile_options(rig_board_drive_gen PRIVATE ${ILCRIG_C_WARNINGS})
target_link_libraries(rig_board_drive_gen PRIVATE m)
add_custom_command(
  OUTPUT ${board_gen}/rig_board_drive.h ${board_gen}/drive.csv
  COMMAND ${CMAKE_COMMAND} -E make_directory ${board_gen}
  COMMAND rig_board_drive_gen ${RIG_BOARD_QEMU_RATE} ${RIG_BOARD_QEMU_SAMPLES}
          ${board_gen}/rig_board_drive.h ${board_gen}/drive.csv
  DEPENDS rig_board_drive_gen
  COMMENT "board: fixed drive of the QEMU harness"
  VERBATIM)

string(REPLACE ";" "|" board_warnings "${ILCRIG_C_WARNINGS}")

# One board image (rigboard.elf, rigboard_qemu.elf) carrying the coefficients
# of PLANT: build/board-gen<SUFFIX>/ and build/board<SUFFIX>/.
function(rig_board_image target suffix plant)
  set(gen ${CMAKE_BINARY_DIR}/board-gen${suffix})
  set(bin ${CMAKE_BINARY_DIR}/board${suffix})
  add_custom_command(
    OUTPUT ${gen}/rig_board_coeffs.h ${gen}/rig_board_rates.h
    COMMAND ${CMAKE_COMMAND} -DRIGSIM=$<TARGET_FILE:rigsim> -DPLANT=${plant}
            -DRATES=${RIG_BOARD_RATES} -DBITRATE=${RIG_BOARD_BITRATE} -DOUT_DIR=${gen}
            -P ${board_src}/gen_coeffs.cmake
    DEPENDS rigsim ${plant} ${board_src}/gen_coeffs.cmake
    COMMENT "board${suffix}: coefficients from rigsim --dump-coefficients (${plant})"
    VERBATIM)
  set(drive_copy "")
  if(NOT gen STREQUAL board_gen) # the one QEMU drive, copied next to the coefficients
    add_custom_command(
      OUTPUT ${gen}/rig_board_drive.h
      COMMAND ${CMAKE_COMMAND} -E copy ${board_gen}/rig_board_drive.h ${gen}/rig_board_drive.h
      DEPENDS ${board_gen}/rig_board_drive.h
      VERBATIM)
    set(drive_copy ${gen}/rig_board_drive.h)
  endif()
  add_custom_target(${target}_gen ALL DEPENDS
    ${gen}/rig_board_coeffs.h ${gen}/rig_board_rates.h ${drive_copy})
  add_dependencies(${target}_gen rig_board_drive)
  ExternalProject_Add(${target}
    SOURCE_DIR ${board_src}
    BINARY_DIR ${bin}
    LIST_SEPARATOR |
    CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${board_src}/toolchain-arm-none-eabi.cmake
               -DRIG_FIRMWARE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
               -DRIG_GEN_DIR=${gen}
               -DRIG_C_WARNINGS=${board_warnings}
               -DBOARD_DRIVE_SAMPLES=${RIG_BOARD_DRIVE_SAMPLES}
               -DBOARD_NODE=${RIG_BOARD_NODE}
               -DBOARD_CAN_BITRATE=${RIG_BOARD_BITRATE}
               -DRIG_QEMU_HARNESS=ON
    BUILD_ALWAYS ON
    INSTALL_COMMAND ""
    DEPENDS ${target}_gen
    USES_TERMINAL_BUILD OFF)
endfunction()

add_custom_target(rig_board_drive ALL DEPENDS ${board_gen}/rig_board_drive.h ${board_gen}/drive.csv)
rig_board_image(rigboard "" ${RIG_BOARD_PLANT})
# The hydraulic rig too: the physics fits the flash and stays bit-exact
# (tests/board/board.cmake checks both images).
set(RIG_BOARD_PLANT_HYD ${CMAKE_SOURCE_DIR}/hil/plants/mts850.ini)
set_property(GLOBAL PROPERTY RIG_BOARD_HYD_BINARY_DIR ${CMAKE_BINARY_DIR}/board-mts850)
set_property(GLOBAL PROPERTY RIG_BOARD_HYD_PLANT ${RIG_BOARD_PLANT_HYD})
rig_board_image(rigboard_mts850 "-mts850" ${RIG_BOARD_PLANT_HYD})
