# walkerctl: diagnostics and tools CLI, one file per sub-command.
file(GLOB WALKERCTL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(walkerctl ${WALKERCTL_SOURCES})
target_link_libraries(walkerctl PRIVATE walker_app CLI11::CLI11)
walker_target_defaults(walkerctl)
walker_quick_compile(walkerctl)
