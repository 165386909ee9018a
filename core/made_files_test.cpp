#include "core/made_files.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

namespace fdof {
namespace {

namespace fs = std::filesystem;

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("fdof_made_files_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void make_file(const fs::path& path) { std::ofstream(path) << "partial"; }

// Runs `body` in a child process and returns how it ended (waitpid's status). The child starts
// with the signals' default actions and none blocked: a test run in the background of a shell
// without job control inherits SIGINT ignored, which the handler rightly leaves so.
template <class Body>
int in_child(Body&& body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    for (const int signal_number : {SIGINT, SIGTERM, SIGHUP}) std::signal(signal_number, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    body();
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

TEST(MadeFiles, ASignalRemovesWhatIsTrackedAndEndsTheProcessAsItWould) {
  const fs::path dir = fresh_folder("signal");
  const fs::path made = dir / "out", temporary = made / ".render.exr.tmp-1", nested = made / "a" / "b";
  const fs::path kept = dir / "kept.exr", untracked = dir / ".other.tmp-2";
  const int status = in_child([&] {
    remove_made_files_on_signals();
    // Tracked before each is made, the folders as OutputFolder makes them.
    for (const fs::path& f : {made, made / "a", nested}) {
      track_made_file(f.string());
      fs::create_directory(f);
    }
    track_made_file(temporary.string());
    make_file(temporary);
    track_made_file((nested / "x.png").string());
    make_file(nested / "x.png");
    // Put in place, and so untracked: it stays.
    track_made_file(kept.string());
    make_file(kept);
    untrack_made_file(kept.string());
    make_file(untracked);
    ::raise(SIGINT);
    ::_exit(3);  // not reached: the signal ends the process
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_FALSE(fs::exists(made)) << "the made folders, emptied, go too";
  EXPECT_TRUE(fs::exists(kept));
  EXPECT_TRUE(fs::exists(untracked)) << "only what was tracked is removed";
  fs::remove_all(dir);
}

TEST(MadeFiles, AFolderThatHoldsOtherFilesStays) {
  const fs::path dir = fresh_folder("folder");
  const fs::path made = dir / "out";
  const int status = in_child([&] {
    remove_made_files_on_signals();
    track_made_file(made.string());
    fs::create_directory(made);
    track_made_file((made / ".a.tmp").string());
    make_file(made / ".a.tmp");
    make_file(made / "users.txt");
    ::raise(SIGTERM);
  });
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_FALSE(fs::exists(made / ".a.tmp"));
  EXPECT_TRUE(fs::exists(made / "users.txt"));
  fs::remove_all(dir);
}

// A signal while files are renamed into place waits for the renames to end: a replaced file's
// only copy is then its backup, which the handler would remove.
TEST(MadeFiles, ASignalDuringACommitWaitsForItsEnd) {
  const fs::path dir = fresh_folder("commit");
  const fs::path backup = dir / ".out.exr.tmp-1.old", during = dir / "during";
  const int status = in_child([&] {
    remove_made_files_on_signals();
    track_made_file(backup.string());
    make_file(backup);
    {
      const MadeFilesCommit commit;
      ::raise(SIGINT);
      // Still running, the backup still there.
      if (fs::exists(backup)) make_file(during);
    }
    ::_exit(3);  // not reached: the commit's end acts on the signal
  });
  ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGINT);
  EXPECT_TRUE(fs::exists(during)) << "the signal waited for the commit";
  EXPECT_FALSE(fs::exists(backup)) << "and then removed what was tracked";
  fs::remove_all(dir);
}

TEST(MadeFiles, ASignalTheProcessWasStartedIgnoringStaysIgnored) {
  const fs::path dir = fresh_folder("ignored");
  const fs::path temporary = dir / ".a.tmp";
  const int status = in_child([&] {
    std::signal(SIGHUP, SIG_IGN);  // as nohup starts it
    remove_made_files_on_signals();
    track_made_file(temporary.string());
    make_file(temporary);
    ::raise(SIGHUP);
    ::_exit(7);
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 7);
  EXPECT_TRUE(fs::exists(temporary));
  fs::remove_all(dir);
}

TEST(MadeFiles, TrackingCountsWhatIsHeldAndIgnoresWhatIsNot) {
  const size_t before = made_files_tracked();
  track_made_file("/tmp/fdof_made_files_count_a");
  track_made_file("/tmp/fdof_made_files_count_b");
  EXPECT_EQ(made_files_tracked(), before + 2);
  untrack_made_file("/tmp/fdof_made_files_count_a");
  untrack_made_file("/tmp/fdof_made_files_never_tracked");
  EXPECT_EQ(made_files_tracked(), before + 1);
  untrack_made_file("/tmp/fdof_made_files_count_b");
  EXPECT_EQ(made_files_tracked(), before);
  track_made_file(std::string(5000, 'x'));  // longer than a path can be: not tracked
  EXPECT_EQ(made_files_tracked(), before);
}

}  // namespace
}  // namespace fdof
