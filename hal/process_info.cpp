#include "walker/hal/process_info.hpp"

#include <grp.h>
#include <pwd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <vector>

namespace walker::hal {

namespace {

// getgr*_r / getpw*_r report a too-small buffer with ERANGE; entries with many members (a large
// group) need more than sysconf's suggestion, so grow until it fits (bounded).
constexpr std::size_t kFirstBuffer = 1024;
constexpr std::size_t kLargestBuffer = 1 << 20;

template <typename Entry, typename Lookup>
int lookupEntry(Entry& entry, Entry*& found, std::vector<char>& buffer, Lookup lookup) {
  buffer.resize(kFirstBuffer);
  for (;;) {
    found = nullptr;
    const int rc = lookup(&entry, buffer.data(), buffer.size(), &found);
    if (rc != ERANGE || buffer.size() >= kLargestBuffer) return rc;
    buffer.resize(buffer.size() * 2);
  }
}

}  // namespace

std::string processName(pid_t pid) {
  std::ifstream comm("/proc/" + std::to_string(pid) + "/comm");
  std::string name;
  if (!comm || !std::getline(comm, name)) return {};
  return name;
}

std::optional<gid_t> lookupGroup(const std::string& name, std::string& error) {
  group entry{};
  group* found = nullptr;
  std::vector<char> buffer;
  const int rc =
      lookupEntry(entry, found, buffer, [&](group* e, char* b, std::size_t n, group** r) {
        return ::getgrnam_r(name.c_str(), e, b, n, r);
      });
  if (found != nullptr) return found->gr_gid;
  error = "group \"" + name + "\": " + (rc == 0 ? "no such group" : std::strerror(rc));
  return std::nullopt;
}

std::string groupName(gid_t gid) {
  group entry{};
  group* found = nullptr;
  std::vector<char> buffer;
  lookupEntry(entry, found, buffer, [&](group* e, char* b, std::size_t n, group** r) {
    return ::getgrgid_r(gid, e, b, n, r);
  });
  return found != nullptr ? std::string(found->gr_name) : std::to_string(gid);
}

std::string userName(uid_t uid) {
  passwd entry{};
  passwd* found = nullptr;
  std::vector<char> buffer;
  lookupEntry(entry, found, buffer, [&](passwd* e, char* b, std::size_t n, passwd** r) {
    return ::getpwuid_r(uid, e, b, n, r);
  });
  return found != nullptr ? std::string(found->pw_name) : std::to_string(uid);
}

}  // namespace walker::hal
