# walker_hal: devices, sockets, clocks. Interfaces in hal/include/walker/hal/, implementations here.
# libsodium: HMAC-SHA256 of the speed datagrams (allocation-free, unlike OpenSSL 3's EVP_MAC).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)

file(GLOB_RECURSE WALKER_HAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(walker_hal STATIC ${WALKER_HAL_SOURCES})
target_include_directories(walker_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(walker_hal PUBLIC walker_core Threads::Threads PRIVATE PkgConfig::SODIUM)
walker_target_defaults(walker_hal)
