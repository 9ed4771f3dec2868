#pragma once
// Who a process is, for messages and permission checks: its command name, and the system's
// group database (user and group names). Off the real-time path: these read /proc and NSS.
#include <sys/types.h>

#include <optional>
#include <string>

namespace walker::hal {

/// The command name of process `pid` (/proc/PID/comm, at most 15 characters), or "" when the
/// process is gone or its /proc entry is hidden (hidepid).
std::string processName(pid_t pid);

/// The gid of the group called `name`; nullopt with `error` naming it ("group \"walkr\": no such
/// group") when there is none or the lookup failed.
std::optional<gid_t> lookupGroup(const std::string& name, std::string& error);

/// The name of group `gid`, or its number as text when the database does not know it.
std::string groupName(gid_t gid);

/// The name of user `uid`, or its number as text when the database does not know it.
std::string userName(uid_t uid);

}  // namespace walker::hal
