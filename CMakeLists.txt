# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.16)
project(skyvis VERSION 0.1.0 LANGUAGES CXX)

option(SKYVIS_BUILD_TESTS "Build the C++ tests (ctest)" ${PROJECT_IS_TOP_LEVEL})
option(SKYVIS_BUILD_TOOLS "Build the C++ replay and benchmark tools" ${PROJECT_IS_TOP_LEVEL})
option(SKYVIS_BUILD_PYTHON "Build the pybind11 module skyvis._core" OFF)
option(SKYVIS_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

# Warnings for our own targets only.
set(SKYVIS_WARNINGS -Wall -Wextra -Wconversion -Wpedantic)

if(SKYVIS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(skyvis_core
  src/status.cpp
  src/geodesy.cpp
  src/engine.cpp
  src/ubx/parser.cpp
  src/ubx/decode_rxm.cpp
  src/ubx/decode_nav.cpp
  src/ubx/decode_mon.cpp
  src/ubx/signals.cpp
  src/nav/ephemeris_store.cpp
  src/nav/gps_lnav.cpp
  src/nav/gal_inav.cpp
  src/nav/bds_d1d2.cpp
  src/nav/glo_strings.cpp
  src/nav/nav_decoder.cpp
  src/nav/gnss_time.cpp
  src/nav/sat_state.cpp
  src/nav/geometry.cpp
  src/nav/iono.cpp
  src/nav/tropo.cpp
  src/nav/satellite_prediction.cpp
  src/nav/rinex_nav.cpp
  src/solution.cpp
  src/solve/position_stage.cpp
  src/solve/small_cholesky.cpp
  src/solve/wls.cpp
  src/classify/svm.cpp
  src/classify/svm_model_file.cpp
  src/classify/features.cpp
  src/classify/classifier.cpp
  src/skymask/skymask.cpp
  src/skymask/accumulator.cpp
  src/skymask/skymask_stage.cpp
  src/skymask/periodic_spline.cpp
  src/skymask/spline_estimator.cpp
  src/skymask/svm_estimator.cpp
  src/skymask/combined_estimator.cpp
)
add_library(skyvis::core ALIAS skyvis_core)
target_include_directories(skyvis_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(skyvis_core PUBLIC Eigen3::Eigen)
# Capacity overrides of config.hpp (e.g. SKYVIS_MAX_MEASUREMENTS=32), PUBLIC: the installed
# package passes them on, so a consumer compiles with the values the library was built with
# (a mismatch fails to link: config.hpp, Capacities).
set(SKYVIS_CAPACITIES "" CACHE STRING "config.hpp overrides, a ;-list of NAME=VALUE")
target_compile_definitions(skyvis_core PUBLIC ${SKYVIS_CAPACITIES})
target_compile_features(skyvis_core PUBLIC cxx_std_17)
# The core is exception-free by design (Status codes), so it builds the same for firmware.
target_compile_options(skyvis_core PRIVATE ${SKYVIS_WARNINGS} -fno-exceptions)
set_target_properties(skyvis_core PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME core)

if(SKYVIS_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(SKYVIS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(SKYVIS_BUILD_PYTHON)
  add_subdirectory(python/bindings)
endif()

# Installable CMake package: find_package(skyvis) → skyvis::core. Not part of the Python wheel.
if(NOT SKBUILD)
  include(CMakePackageConfigHelpers)
  install(TARGETS skyvis_core EXPORT skyvisTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/skyvis DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT skyvisTargets NAMESPACE skyvis:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/skyvis)
  configure_package_config_file(cmake/skyvisConfig.cmake.in
    ${PROJECT_BINARY_DIR}/skyvisConfig.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/skyvis)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/skyvisConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/skyvisConfig.cmake ${PROJECT_BINARY_DIR}/skyvisConfigVersion.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/skyvis)
endif()
