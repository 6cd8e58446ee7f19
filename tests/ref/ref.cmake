# tests/ref/ref.cmake: the C++/Eigen double-precision
# reference of the plant and loop, side by side with the fixed-point core.
# The linear plants run on the reference's own multisine and pink noise; the
# hydraulic ones on the standard reference set (ilcrig.signals.reference_set,
# written by standard_set.py with the project's virtualenv) at 250, 1000 and
# 5000 Hz.
find_path(EIGEN3_INCLUDE_DIR Eigen/Dense PATH_SUFFIXES eigen3)
if(NOT EIGEN3_INCLUDE_DIR)
  message(FATAL_ERROR "Eigen not found: apt-get install libeigen3-dev (make setup installs it)")
endif()
add_executable(ref_vs_core ${CMAKE_CURRENT_LIST_DIR}/ref_vs_core.cpp)
set_target_properties(ref_vs_core PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_include_directories(ref_vs_core SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})
target_compile_options(ref_vs_core PRIVATE -O2 -Wall -Wextra -Werror)
target_link_libraries(ref_vs_core PRIVATE rig_params)
set(RIG_REF_SIGNALS ${CMAKE_BINARY_DIR}/ref-signals)
add_test(NAME core.ref_vs_core
         COMMAND sh -c "'${RIG_VENV_PYTHON}' '${CMAKE_CURRENT_LIST_DIR}/standard_set.py' '${RIG_REF_SIGNALS}' && '$<TARGET_FILE:ref_vs_core>' --signals '${RIG_REF_SIGNALS}' \"$@\""
                 ref_vs_core
                 ${CMAKE_SOURCE_DIR}/hil/plants/linear.ini
                 ${CMAKE_SOURCE_DIR}/hil/plants/linear-damper.ini
                 ${CMAKE_SOURCE_DIR}/hil/plants/default.ini
                 ${CMAKE_SOURCE_DIR}/bench/core/all-features.ini
                 ${CMAKE_SOURCE_DIR}/hil/plants/mts850.ini
                 ${CMAKE_SOURCE_DIR}/bench/core/all-physics.ini
                 ${CMAKE_SOURCE_DIR}/tests/c/plants/single-rod.ini)
set_tests_properties(core.ref_vs_core PROPERTIES TIMEOUT 900)

# The coupled specimen of issue #18 (a rigid body on 2..4 platens, tyre
# lift-off) in double: its own executable, so that the ref_vs_core compile does
# not grow; checked against the host's car (statics, modes) and the analytic
# beam, then the shipped plant files hil/plants/four-poster.ini (MIDSIZE on
# four linear.ini platens) and two-poster.ini (the beam on two), each through
# rig_params_load and rig_params_to_axes into the core's rig_axes, against the
# reference's N axes + specimen built from the same parsed values and
# integrated together (a raised sine and the standard road on axis 1; a
# reference with the platen force's sign flipped must fail). Its signals go to their own folder: ctest -j may run
# core.ref_vs_core's writer at the same time.
add_executable(ref_coupled ${CMAKE_CURRENT_LIST_DIR}/ref_coupled.cpp)
set_target_properties(ref_coupled PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
target_include_directories(ref_coupled SYSTEM PRIVATE ${EIGEN3_INCLUDE_DIR})
target_compile_options(ref_coupled PRIVATE -O2 -Wall -Wextra -Werror)
target_link_libraries(ref_coupled PRIVATE rig_params)
set(RIG_REF_COUPLED_SIGNALS ${CMAKE_BINARY_DIR}/ref-signals-coupled)
add_test(NAME core.ref_coupled
         COMMAND sh -c "'${RIG_VENV_PYTHON}' '${CMAKE_CURRENT_LIST_DIR}/standard_set.py' '${RIG_REF_COUPLED_SIGNALS}' 500 1000 && '$<TARGET_FILE:ref_coupled>' --signals '${RIG_REF_COUPLED_SIGNALS}' '${CMAKE_SOURCE_DIR}/hil/plants/four-poster.ini' '${CMAKE_SOURCE_DIR}/hil/plants/two-poster.ini'")
set_tests_properties(core.ref_coupled PROPERTIES TIMEOUT 300)
