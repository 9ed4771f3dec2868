# walker_core: the pure library. Every .cpp under src/lib/ belongs to it; its public headers are
# include/walker/. It must not include anything from hal/ or src/app/ (checked by tests/lint).
file(GLOB_RECURSE WALKER_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(walker_core STATIC ${WALKER_CORE_SOURCES})
target_include_directories(walker_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(walker_core PUBLIC Eigen3::Eigen)
# CRC-32 (protocol/crc32.hpp) is zlib's: pure computation, allowed in the pure library.
target_link_libraries(walker_core PRIVATE ZLIB::ZLIB)
# The real-time numerics never need exceptions across the loop, but model loading does throw.
target_compile_definitions(walker_core PUBLIC EIGEN_MPL2_ONLY)
walker_target_defaults(walker_core)
