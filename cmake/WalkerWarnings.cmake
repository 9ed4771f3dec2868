# Project-wide warning and sanitizer settings, applied per target so that third-party code
# (Eigen, gtest) is not compiled with our -Werror.
option(WALKER_WERROR "Treat warnings as errors in walkerd's own targets" ON)
option(WALKER_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)

function(walker_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor
                                           -Wold-style-cast -Wcast-align -Woverloaded-virtual)
  if(WALKER_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(WALKER_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                             -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# Targets whose own code is not on any hot path (test executables, the command-line front-ends)
# compile at -O1: most of a clean build's time is spent optimising GoogleTest, CLI11 and
# nlohmann/json code in them at -O3, and `make test` from a clean clone has a time budget. The
# libraries they link — everything that runs in the loop or the simulator — stay at the build
# type's optimisation.
function(walker_quick_compile target)
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${target} PRIVATE -O1)
  endif()
endfunction()
