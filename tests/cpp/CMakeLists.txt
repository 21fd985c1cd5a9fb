find_package(doctest REQUIRED)

set(SKYVIS_TEST_DEFS
  SKYVIS_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
  SKYVIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SKYVIS_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

# doctest's main() compiled once for every test executable.
add_library(skyvis_test_main OBJECT test_main.cpp)
target_link_libraries(skyvis_test_main PRIVATE doctest::doctest)

function(skyvis_add_test name)
  set(sources ${ARGN})
  list(REMOVE_ITEM sources test_main.cpp)
  add_executable(${name} ${sources} $<TARGET_OBJECTS:skyvis_test_main>)
  target_link_libraries(${name} PRIVATE skyvis_core doctest::doctest)
  target_compile_definitions(${name} PRIVATE ${SKYVIS_TEST_DEFS})
  target_compile_options(${name} PRIVATE ${SKYVIS_WARNINGS})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

skyvis_add_test(test_parser test_main.cpp test_parser.cpp)
skyvis_add_test(test_decode test_main.cpp test_decode.cpp)
skyvis_add_test(test_engine test_main.cpp test_engine.cpp)
skyvis_add_test(test_nav test_main.cpp test_nav.cpp)
skyvis_add_test(test_satstate test_main.cpp test_satstate.cpp)
skyvis_add_test(test_wls test_main.cpp test_wls.cpp)
skyvis_add_test(test_position test_main.cpp test_position.cpp)
skyvis_add_test(test_rinex_nav test_main.cpp test_rinex_nav.cpp)
skyvis_add_test(test_svm test_main.cpp test_svm.cpp)
skyvis_add_test(test_classify test_main.cpp test_classify.cpp)
skyvis_add_test(test_accumulator test_main.cpp test_accumulator.cpp)
skyvis_add_test(test_skymask test_main.cpp test_skymask.cpp)
# Replaces the global allocation functions: its own executable.
skyvis_add_test(test_no_alloc test_main.cpp test_no_alloc.cpp)

# The core again with tiny capacities, so every overflow path runs (littlefs/ETL habit).
get_target_property(SKYVIS_CORE_SOURCES skyvis_core SOURCES)
list(TRANSFORM SKYVIS_CORE_SOURCES PREPEND "${PROJECT_SOURCE_DIR}/")
add_library(skyvis_core_tiny STATIC ${SKYVIS_CORE_SOURCES})
target_include_directories(skyvis_core_tiny PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(skyvis_core_tiny PUBLIC Eigen3::Eigen)
target_compile_definitions(skyvis_core_tiny PUBLIC
  SKYVIS_MAX_MEASUREMENTS=8 SKYVIS_MAX_NAVSAT_SVS=8 SKYVIS_MAX_MONVER_EXTENSIONS=2
  SKYVIS_MAX_MESSAGE_TYPES=3 SKYVIS_MAX_SFRBX_WORDS=10 SKYVIS_MAX_GLONASS_SATS=1
  SKYVIS_MAX_SKYMASK_POINTS=16 SKYVIS_MAX_CLOCK_SYSTEMS=2 SKYVIS_MAX_SOLVE_SATELLITES=4)
target_compile_options(skyvis_core_tiny PRIVATE -fno-exceptions)
add_executable(test_capacity test_capacity.cpp $<TARGET_OBJECTS:skyvis_test_main>)
target_link_libraries(test_capacity PRIVATE skyvis_core_tiny doctest::doctest)
target_compile_definitions(test_capacity PRIVATE ${SKYVIS_TEST_DEFS})
add_test(NAME test_capacity COMMAND test_capacity)

# Code compiled with other capacities than the library must not link (config.hpp, Capacities):
# built on demand by the test, which passes when the linker names the missing constructor.
# The probe changes a capacity the library was built with at its default: the first of these
# that SKYVIS_CAPACITIES leaves alone, one above that default (config.hpp).
set(_probe_define "")
foreach(_candidate "SKYVIS_MAX_MONVER_EXTENSIONS=10" "SKYVIS_MAX_MESSAGE_TYPES=64" "SKYVIS_MAX_CN0_THRESHOLDS=16")
  string(REPLACE "=" ";" _parts "${_candidate}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _default)
  if(NOT _probe_define AND NOT "${SKYVIS_CAPACITIES}" MATCHES "${_name}=")
    math(EXPR _other "${_default} + 1")
    set(_probe_define "${_name}=${_other}")
  endif()
endforeach()
add_executable(abi_mismatch_probe EXCLUDE_FROM_ALL abi_mismatch_probe.cpp)
target_link_libraries(abi_mismatch_probe PRIVATE skyvis_core)
target_compile_definitions(abi_mismatch_probe PRIVATE ${_probe_define})
add_test(NAME test_capacity_mismatch_fails_to_link
  COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target abi_mismatch_probe)
set_tests_properties(test_capacity_mismatch_fails_to_link PROPERTIES
  PASS_REGULAR_EXPRESSION "undefined reference to [^\n]*Engine::Engine[^\n]*CapacitiesTag")

# find_package(skyvis) from a separate consumer project against a fresh install of this build.
add_test(NAME test_consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DSKYVIS_BUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
    -DLOG_FILE=${PROJECT_SOURCE_DIR}/tests/data/f9p_multignss_rawx_sfrbx_75s.ubx
    -P ${PROJECT_SOURCE_DIR}/tests/consumer/run_consumer_test.cmake)
