// process_dead(): a pid is dead when it is gone or a zombie, alive while it runs, and asking
// about a process that ends during the question is an answer, never an exception.
#include "coordinator/stale_reclaim.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <vector>

namespace granair::coordinator {
namespace {

pid_t child_that_sleeps() {
    const pid_t pid = ::fork();
    if (pid == 0) {
        ::pause();
        ::_exit(0);
    }
    return pid;
}

TEST(ProcessDead, ALivingProcessIsAliveAZombieAndAReapedOneAreDead) {
    EXPECT_FALSE(process_dead(::getpid()));
    const pid_t pid = child_that_sleeps();
    ASSERT_GT(pid, 0);
    EXPECT_FALSE(process_dead(pid));
    ::kill(pid, SIGKILL);
    // Not reaped yet: a zombie ("Z" in /proc/<pid>/stat). The kill takes effect within a few
    // scheduler ticks; 2 s is far beyond that on a loaded machine.
    bool zombie = false;
    for (int i = 0; i < 2000 && !zombie; ++i) {
        zombie = process_dead(pid);
        if (!zombie) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_TRUE(zombie);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(process_dead(pid));
}

// The coordinator's start-up reclaim asks about pids that may be ending that instant: read(2)
// of /proc/<pid>/stat then fails with ESRCH. That once escaped as an uncaught
// std::ios_base::failure and aborted a coordinator in CI. Here children are reaped while a
// thread keeps asking; each answer must be a bool, whatever moment the reap hits.
TEST(ProcessDead, AProcessReapedWhileBeingAskedAboutIsAnAnswerNotACrash) {
    for (int round = 0; round < 200; ++round) {
        const pid_t pid = child_that_sleeps();
        ASSERT_GT(pid, 0);
        std::thread asker([pid] {
            for (int i = 0; i < 200; ++i)
                (void)process_dead(pid);
        });
        ::kill(pid, SIGKILL);
        int status = 0;
        ::waitpid(pid, &status, 0);
        asker.join();
        EXPECT_TRUE(process_dead(pid)) << "pid " << pid;
    }
}

}  // namespace
}  // namespace granair::coordinator
