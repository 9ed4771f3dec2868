# walkerd: the real-time controller daemon (SPEC §2, §8, §10).
file(GLOB WALKERD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(walkerd ${WALKERD_SOURCES})
target_link_libraries(walkerd PRIVATE walker_app CLI11::CLI11)
target_compile_definitions(walkerd PRIVATE WALKERD_VERSION="${PROJECT_VERSION}")
walker_target_defaults(walkerd)
