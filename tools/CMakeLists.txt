# C++ command-line tools over the core: replay a log (counters, timing) for benchmarks and
# sanitizer runs over real logs.
add_executable(skyvis_replay replay_main.cpp)
target_link_libraries(skyvis_replay PRIVATE skyvis_core)
target_compile_options(skyvis_replay PRIVATE ${SKYVIS_WARNINGS})

# Times the per-epoch stages on one epoch with every satellite a real ephemeris puts in view.
add_executable(skyvis_bench_epoch bench_epoch_main.cpp)
target_link_libraries(skyvis_bench_epoch PRIVATE skyvis_core)
target_compile_options(skyvis_bench_epoch PRIVATE ${SKYVIS_WARNINGS})

# Times the LOS/NLOS stage on an epoch of N satellites and the SMO trainer on P points.
add_executable(skyvis_bench_classify bench_classify_main.cpp)
target_link_libraries(skyvis_bench_classify PRIVATE skyvis_core)
target_compile_options(skyvis_bench_classify PRIVATE ${SKYVIS_WARNINGS})

# Times the skymask estimators (spline on 60 GNSS points, SVM on 60 GNSS + 200 LEO points).
add_executable(skyvis_bench_skymask bench_skymask_main.cpp)
target_link_libraries(skyvis_bench_skymask PRIVATE skyvis_core)
target_compile_options(skyvis_bench_skymask PRIVATE ${SKYVIS_WARNINGS})
