# SPDX-License-Identifier: BSD-3-Clause
# A minimal bare-metal image around skyvis_core, to prove the footprint claim (README
# "Footprint"): cmake -S tools/firmware -B build/fw -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/arm-cortex-m7.cmake
# The same sources as the host build; capacities come from config.hpp (or -DSKYVIS_MAX_... flags).
cmake_minimum_required(VERSION 3.20)
project(skyvis_firmware C CXX)

set(SKYVIS_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(SKYVIS_BUILD_TOOLS OFF CACHE BOOL "" FORCE)
set(SKYVIS_BUILD_PYTHON OFF CACHE BOOL "" FORCE)
add_subdirectory(../.. skyvis EXCLUDE_FROM_ALL)
# Capacity overrides: -DSKYVIS_CAPACITIES=… (the core's CMakeLists), so the image and the core agree.

# The packaged SVM model embedded as a string, as firmware would ship it.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/../../python/skyvis/data/los_nlos_svm.txt SKYVIS_SVM_MODEL_TEXT)
configure_file(svm_model.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/svm_model.cpp @ONLY)

add_executable(skyvis_fw main.cpp startup.cpp syscalls.cpp ${CMAKE_CURRENT_BINARY_DIR}/svm_model.cpp)
set_target_properties(skyvis_fw PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7.ld)
target_link_libraries(skyvis_fw PRIVATE skyvis_core m)
target_link_options(skyvis_fw PRIVATE
  -T${CMAKE_CURRENT_SOURCE_DIR}/cortex_m7.ld
  -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/skyvis_fw.map
  -Wl,--print-memory-usage)

# Per-function stack use and call edges (GCC .ci files), for the worst-case stack depth that
# tools/footprint.py checks against the linker script's STACK_BUDGET.
target_compile_options(skyvis_core PRIVATE -fcallgraph-info=su)
target_compile_options(skyvis_fw PRIVATE -fcallgraph-info=su)
