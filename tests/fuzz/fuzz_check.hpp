#pragma once
// The fuzzers' invariant check: a broken invariant must be a crash, so that libFuzzer stops and
// saves the input that broke it (a silent EXPECT would let the run continue and "pass").
#include <cstdio>
#include <cstdlib>

namespace walker::fuzz {

[[noreturn]] inline void invariantBroken(const char* what, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: fuzz invariant broken: %s\n", file, line, what);
  std::abort();
}

}  // namespace walker::fuzz

#define FUZZ_CHECK(condition)         \
  ((condition) ? static_cast<void>(0) \
               : walker::fuzz::invariantBroken(#condition, __FILE__, __LINE__))
