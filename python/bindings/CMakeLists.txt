# pybind11 module skyvis._core: thin bindings, no logic (STYLE.md "Bindings").
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)
pybind11_add_module(_core MODULE module.cpp bind_engine.cpp bind_ubx.cpp bind_svm.cpp bind_skymask.cpp)
target_link_libraries(_core PRIVATE skyvis_core)
install(TARGETS _core LIBRARY DESTINATION skyvis)
