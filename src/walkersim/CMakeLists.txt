# walkersim: the simulated walker behind real wire protocols (pseudo-terminals and UDP).
file(GLOB WALKERSIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(walkersim ${WALKERSIM_SOURCES})
target_link_libraries(walkersim PRIVATE walker_app CLI11::CLI11)
walker_target_defaults(walkersim)
