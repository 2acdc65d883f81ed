#pragma once
// What a coordinator killed with -9 leaves behind, reclaimed by the next one: its ipc folder
// (/tmp/granair-XXXXXX, with the socket) and the shared-memory segments of its nodes
// (/dev/shm/granair-<pid>-<n>; the nodes die with it, PR_SET_PDEATHSIG, so they cannot remove
// them). The rule, the same for both: the name is granair's own pattern, the entry belongs to
// this user, and the process that made it is dead (kill(pid, 0) fails with ESRCH, or it is a
// zombie). A live
// process's entries are never touched, whatever it claims; an ipc folder says its owner in
// the file owner.pid that mark_ipc_dir() writes into it (a folder without one is left alone).
#include <string>

namespace granair::coordinator {

// Writes this process's pid into DIR/owner.pid (DIR: a fresh ipc folder).
void mark_ipc_dir(const std::string& dir);

// Whether no process `pid` runs (none exists, or it is a zombie).
bool process_dead(long pid);

struct Reclaimed {
    int ipc_dirs = 0, segments = 0;
};

// Removes the stale ipc folders in `tmp` and segments in `shm` by the rule above.
Reclaimed reclaim_stale(const std::string& tmp = "/tmp", const std::string& shm = "/dev/shm");

}  // namespace granair::coordinator
