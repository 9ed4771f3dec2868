# walker-soak: walkerd's own loop (the walker_daemon library) for simulated hours with injected
# faults (make soak, docs/soak.md).
add_executable(walker-soak ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/soak.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/soak_report.cpp)
target_link_libraries(walker-soak PRIVATE walker_daemon CLI11::CLI11)
walker_target_defaults(walker-soak)
