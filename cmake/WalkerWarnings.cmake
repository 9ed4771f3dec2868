# Project-wide warning and sanitizer settings, applied per target so that third-party code
# (Eigen, gtest) is not compiled with our -Werror.
option(WALKER_WERROR "Treat warnings as errors in walkerd's own targets" ON)
option(WALKER_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
# `make tsan` (build-tsan): the threaded tests and walkerd under ThreadSanitizer. It cannot share a
# build with ASan (the two runtimes each own the address space's shadow).
option(WALKER_TSAN "Build with ThreadSanitizer" OFF)
if(WALKER_SANITIZE AND WALKER_TSAN)
  message(FATAL_ERROR "WALKER_SANITIZE and WALKER_TSAN exclude each other: use two build folders")
endif()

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
  if(WALKER_TSAN)
    # -Wno-tsan: gcc warns that ThreadSanitizer ignores std::atomic_thread_fence (util::SeqLock's
    # two fences). Nothing is hidden by it: every word SeqLock shares is an atomic, which
    # ThreadSanitizer never reports; what it cannot check is the fences' ordering, which the
    # torn-value tests do (tests/util/test_seqlock.cpp).
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer -Wno-tsan)
    target_link_options(${target} PRIVATE -fsanitize=thread)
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
