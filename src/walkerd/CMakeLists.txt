# walkerd: the real-time controller daemon (SPEC §2, §8, §10). Everything but main.cpp is the
# walker_daemon library, so the tests can drive its pieces.
file(GLOB WALKER_DAEMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM WALKER_DAEMON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(walker_daemon STATIC ${WALKER_DAEMON_SOURCES})
target_include_directories(walker_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(walker_daemon PUBLIC walker_app)
target_compile_definitions(walker_daemon PRIVATE WALKERD_VERSION="${PROJECT_VERSION}")
walker_target_defaults(walker_daemon)

add_executable(walkerd ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(walkerd PRIVATE walker_daemon CLI11::CLI11)
target_compile_definitions(walkerd PRIVATE WALKERD_VERSION="${PROJECT_VERSION}")
walker_target_defaults(walkerd)
