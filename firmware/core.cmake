# core.cmake: ports/common (the one plant-parameter table and parser, the
# start-up conversion to fixed point and the board-header emitter; floats are
# allowed there only) and `rigsim`. Included from firmware/CMakeLists.txt
# after rig_core is defined.
set(RIG_COMMON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_params.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_zoh.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_hyd_phys.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_coeffs.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_specimen_coeffs.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_capacity.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_coeffs_print.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_single_axis.c
    ${CMAKE_CURRENT_SOURCE_DIR}/ports/common/rig_axes_coeffs.c)
add_library(rig_params STATIC ${RIG_COMMON_SOURCES})
target_include_directories(rig_params PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/ports/common)
target_link_libraries(rig_params PUBLIC rig_core m)
# -Wdouble-promotion stays on; the conversion is double throughout.
target_compile_options(rig_params PRIVATE ${ILCRIG_C_WARNINGS})
target_compile_definitions(rig_params PRIVATE _POSIX_C_SOURCE=200809L)

add_executable(rigsim ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rigsim.c
                      ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rig_drive_csv.c
                      ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rig_cli.c)
target_link_libraries(rigsim PRIVATE rig_params)
target_compile_options(rigsim PRIVATE ${ILCRIG_C_WARNINGS})
target_compile_definitions(rigsim PRIVATE _POSIX_C_SOURCE=200809L)

# bench/core.sh: callgrind Ir per tick of rig_loop_step (no pass/fail).
add_executable(bench_core ${CMAKE_SOURCE_DIR}/bench/core/bench_core.c)
target_link_libraries(bench_core PRIVATE rig_params)
target_compile_options(bench_core PRIVATE ${ILCRIG_C_WARNINGS})
target_compile_definitions(bench_core PRIVATE _POSIX_C_SOURCE=200809L)

# The core (and the generated frame code) in C11 as well as C99, and with
# clang as well as gcc, both with the strict warning set: built by `make`, so
# a core that only one standard or one compiler accepts fails the build.
string(REPLACE "-std=c99" "-std=c11" RIG_C11_WARNINGS "${ILCRIG_C_WARNINGS}")
add_library(rig_core_c11 OBJECT ${RIG_CORE_SOURCES} ${RIG_GENERATED_SOURCES})
target_include_directories(rig_core_c11 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core
                                                ${CMAKE_CURRENT_SOURCE_DIR}/generated)
target_compile_options(rig_core_c11 PRIVATE ${RIG_C11_WARNINGS})

rig_require_program(RIG_CLANG clang clang-14 clang)
set(rig_clang_dir ${CMAKE_BINARY_DIR}/clang-core)
set(rig_clang_objects "")
foreach(src ${RIG_CORE_SOURCES} ${RIG_GENERATED_SOURCES})
  get_filename_component(stem ${src} NAME_WE)
  set(obj ${rig_clang_dir}/${stem}.o)
  add_custom_command(OUTPUT ${obj}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${rig_clang_dir}
    COMMAND ${RIG_CLANG} ${ILCRIG_C_WARNINGS} -O2 -I${CMAKE_CURRENT_SOURCE_DIR}/core
            -I${CMAKE_CURRENT_SOURCE_DIR}/generated -c ${src} -o ${obj}
    DEPENDS ${src} ${RIG_CORE_HEADERS}
    COMMENT "clang -Werror: ${stem}.c"
    VERBATIM)
  list(APPEND rig_clang_objects ${obj})
endforeach()
add_custom_target(rig_core_clang ALL DEPENDS ${rig_clang_objects})
