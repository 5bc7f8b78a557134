#pragma once
// Child processes for integration tests: spawn with stdout/stderr to a log file, wait with a
// deadline, always reap (the destructor kills a child still running).

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

extern char** environ;

namespace paxsense::testing {

class Process {
 public:
  // Standard error goes to the same log, or to err_path when one is given.
  Process(const std::vector<std::string>& argv, const std::string& log_path, const std::string& err_path = {}) : log_(log_path) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (err_path.empty())
      posix_spawn_file_actions_adddup2(&fa, 1, 2);
    else
      posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const int rc = posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) throw std::runtime_error("cannot spawn " + argv[0]);
  }
  ~Process() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      int st;
      waitpid(pid_, &st, 0);
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Exit code, or nullopt if still running after timeout_s; -signal when killed by a signal.
  std::optional<int> wait(double timeout_s) {
    if (done_) return code_;
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (true) {
      int st = 0;
      const pid_t r = waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        done_ = true;
        code_ = WIFEXITED(st) ? WEXITSTATUS(st) : -WTERMSIG(st);
        return code_;
      }
      if (std::chrono::steady_clock::now() > end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  void signal(int sig) {
    if (!done_) ::kill(pid_, sig);
  }
  std::string log() const {
    std::ifstream f(log_);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  }
  pid_t pid() const { return pid_; }

 private:
  std::string log_;
  pid_t pid_ = -1;
  bool done_ = false;
  int code_ = 0;
};

// A loopback port that was free a moment ago.
int free_port();

// Runs argv to its end (killed after timeout_s) with its output in log_path, which is removed
// after; returns the exit code (nullopt when it had to be killed) and the output.
std::pair<std::optional<int>, std::string> run_to_end(const std::vector<std::string>& argv, const std::string& log_path,
                                                      double timeout_s = 15);

}  // namespace paxsense::testing
