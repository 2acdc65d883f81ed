#pragma once
// The secret by which a node the coordinator spawned proves it is that node (Hello.spawn_secret;
// docs/protocol.md, "Security"). The coordinator passes it in the child's environment, not on
// its command line: /proc/PID/cmdline is readable by every user, /proc/PID/environ only by the
// process's own user (who could read the node's memory anyway) and root.
#include <cstdlib>
#include <string>

namespace granair::messaging {

inline constexpr const char* kSpawnSecretVariable = "GRANAIR_NODE_SECRET";

// The secret this process was started with ("" if none), removed from the environment so that
// the node's own children do not inherit it.
inline std::string take_spawn_secret() {
    const char* v = std::getenv(kSpawnSecretVariable);
    std::string secret = v ? v : "";
    ::unsetenv(kSpawnSecretVariable);
    return secret;
}

}  // namespace granair::messaging
