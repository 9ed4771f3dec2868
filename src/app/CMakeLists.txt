# walker_app: configuration files (TOML), telemetry files, scenario set-up shared by the CLIs.
file(GLOB_RECURSE WALKER_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(walker_app STATIC ${WALKER_APP_SOURCES})
target_include_directories(walker_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(walker_app PUBLIC walker_core walker_hal tomlplusplus::tomlplusplus
                                        nlohmann_json::nlohmann_json spdlog::spdlog)
# eval-fall reads SisFall archives directly.
target_link_libraries(walker_app PRIVATE LibArchive::LibArchive)
walker_target_defaults(walker_app)
# `walkerctl scenario active --plot` runs tools/plot_active.py (WALKER_TOOLS_DIR overrides).
target_compile_definitions(walker_app PRIVATE WALKER_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
# The log's journald sink: spdlog's systemd sink calls sd_journal_send() of libsystemd.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
target_link_libraries(walker_app PRIVATE PkgConfig::SYSTEMD)
# MCAP recordings' chunks are zstd-compressed (libzstd; mcap_writer.cpp, mcap_reader.cpp).
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
target_link_libraries(walker_app PRIVATE PkgConfig::ZSTD)
# The recordings' metadata names the software that wrote them (recording_metadata.cpp).
target_compile_definitions(walker_app PRIVATE WALKER_VERSION="${PROJECT_VERSION}")
