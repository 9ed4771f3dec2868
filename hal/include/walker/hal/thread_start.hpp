#pragma once
// Starting a thread with an error that names the call. std::thread throws a std::system_error
// whose text is strerror alone ("Operation not permitted" when a system-call filter refuses
// clone3, "Resource temporarily unavailable" at a task limit): a daemon that prints only that
// leaves its operator guessing which call, and why.
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include "walker/hal/io_result.hpp"

namespace walker::hal {

/// std::thread(f); if the thread cannot be created, std::runtime_error("cannot start WHAT:
/// pthread_create: strerror", with errnoText()'s note on a system-call filter).
template <class F>
std::thread startThread(const std::string& what, F&& f) {
  try {
    return std::thread(std::forward<F>(f));
  } catch (const std::system_error& e) {
    throw std::runtime_error("cannot start " + what + ": " +
                             describeErrno("pthread_create", e.code().value()));
  }
}

}  // namespace walker::hal
