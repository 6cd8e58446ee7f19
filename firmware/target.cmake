# target.cmake: section flags for the generated frame code, the Linux
# SocketCAN port and the `rigtarget` executable.

# The generated code still defines *_is_in_phys_range(double): keep every
# function in its own section so the linker drops the unused ones
# (--gc-sections on every image; the board build checks its linked image).
target_compile_options(rig_core PRIVATE -ffunction-sections -fdata-sections)

# The Linux SocketCAN target (the plant-parameter table and start-up
# conversion are library rig_params from core.cmake).
add_executable(rigtarget ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rigtarget.c
                         ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rig_socketcan.c
                         ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rig_cli.c
                         ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rig_rt.c)
target_include_directories(rigtarget PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux)
target_link_libraries(rigtarget PRIVATE rig_params rig_core)
target_compile_options(rigtarget PRIVATE ${ILCRIG_C_WARNINGS})
target_compile_definitions(rigtarget PRIVATE _POSIX_C_SOURCE=200809L _DEFAULT_SOURCE)
target_link_options(rigtarget PRIVATE -Wl,--gc-sections)

# bench/target_jitter.c: the real-time loop over a null port (bench/target-bench).
# Built by `make build` with the same warnings as rigtarget, so that a change of
# the target's interface cannot leave it behind unseen.
add_executable(bench_target_jitter ${CMAKE_SOURCE_DIR}/bench/target_jitter.c
                                   ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux/rig_rt.c)
target_include_directories(bench_target_jitter PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/ports/linux)
target_link_libraries(bench_target_jitter PRIVATE rig_params rig_core)
target_compile_options(bench_target_jitter PRIVATE ${ILCRIG_C_WARNINGS})
target_compile_definitions(bench_target_jitter PRIVATE _POSIX_C_SOURCE=200809L)
