# C++ command-line tools over the core: replay a log (counters, timing) for benchmarks and
# sanitizer runs over real logs, and the per-stage benchmarks.
function(skyvis_add_tool name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE skyvis_core)
  target_compile_options(${name} PRIVATE ${SKYVIS_WARNINGS})
endfunction()

skyvis_add_tool(skyvis_replay replay_main.cpp)
# Times the per-epoch stages on one epoch with every satellite a real ephemeris puts in view.
skyvis_add_tool(skyvis_bench_epoch bench_epoch_main.cpp)
# Times the LOS/NLOS stage on an epoch of N satellites and the SMO trainer on P points.
skyvis_add_tool(skyvis_bench_classify bench_classify_main.cpp)
# Times the skymask estimators (spline on 60 GNSS points, SVM and combined on 60 GNSS + 200 LEO points).
skyvis_add_tool(skyvis_bench_skymask bench_skymask_main.cpp)
