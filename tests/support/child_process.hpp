// Test support: a child process for multi-process tests (fork/exec, log file, kill on destruction).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace ecoflight::test_support {

namespace fs = std::filesystem;

/// Whole file as a string ("" when it cannot be read).
inline std::string read_file(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// One child process: fork/exec with stdout (and stderr, unless a separate file is given) to a log
/// file, environment = ours plus overrides. Killed (SIGKILL) and reaped on destruction.
class Process {
  using Clock = std::chrono::steady_clock;

 public:
  Process(std::string name, const std::vector<std::string>& argv, const std::map<std::string, std::string>& env_overrides,
          const fs::path& stdout_path, const fs::path& stderr_path = {})
      : name_(std::move(name)), stdout_path_(stdout_path), stderr_path_(stderr_path.empty() ? stdout_path : stderr_path) {
    // Everything the child needs is prepared before fork(): after it only async-signal-safe calls.
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e) {
      const std::string kv(*e);
      const auto eq = kv.find('=');
      if (eq != std::string::npos && env_overrides.count(kv.substr(0, eq))) continue;
      env.push_back(kv);
    }
    for (const auto& [k, v] : env_overrides) env.push_back(k + "=" + v);
    std::vector<char*> cargv, cenv;
    for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
    cargv.push_back(nullptr);
    for (const auto& e : env) cenv.push_back(const_cast<char*>(e.c_str()));
    cenv.push_back(nullptr);
    const int out = ::open(stdout_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    const int err = stderr_path_ == stdout_path_ ? out : ::open(stderr_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (out < 0 || err < 0) throw std::runtime_error("cannot open log file " + stdout_path_.string());
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {
      // The child dies with the test process (e.g. when ctest kills it at its TIMEOUT).
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      ::dup2(out, 1);
      ::dup2(err, 2);
      // Do not inherit the test participant's sockets and shared-memory descriptors.
      if (::syscall(SYS_close_range, 3U, ~0U, 0U) != 0)
        for (int fd = 3; fd < 4096; ++fd) ::close(fd);
      ::execve(cargv[0], cargv.data(), cenv.data());
      const char msg[] = "execve failed\n";
      [[maybe_unused]] auto n = ::write(2, msg, sizeof msg - 1);
      ::_exit(127);
    }
    ::close(out);
    if (err != out) ::close(err);
    if (pid_ < 0) throw std::runtime_error("fork failed for " + name_);
  }
  ~Process() { kill_and_reap(); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  /// Exit code (128 + signal number when killed by a signal), nullopt while it runs.
  std::optional<int> poll() {
    if (code_) return code_;
    int st = 0;
    const pid_t r = ::waitpid(pid_, &st, WNOHANG);
    if (r == pid_) code_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return code_;
  }
  /// Polls the child's exit with a short sleep until `timeout_s`; nullopt when it is still running.
  std::optional<int> wait_for(double timeout_s) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    for (;;) {
      if (auto c = poll()) return c;
      if (Clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  void signal(int sig) {
    if (!poll()) ::kill(pid_, sig);
  }
  void kill_and_reap() {
    if (pid_ <= 0 || code_) return;
    if (!poll()) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
      code_ = 128 + SIGKILL;
    }
  }
  std::string log() const { return read_file(stdout_path_); }
  std::string err_log() const { return read_file(stderr_path_); }

 private:
  std::string name_;
  fs::path stdout_path_, stderr_path_;
  pid_t pid_ = -1;
  std::optional<int> code_;
};

/// Stops a supervisor (ecoflight-launch) with SIGTERM when the scope ends, so that it tears down
/// its own children (SIGINT, SIGTERM, SIGKILL over 10 s). The Process's destructor sends SIGKILL,
/// which would leave the services it started running as orphans after a failed assertion.
struct TerminateOnExit {
  Process& process;
  double grace_s;
  explicit TerminateOnExit(Process& p, double grace = 20) : process(p), grace_s(grace) {}
  TerminateOnExit(const TerminateOnExit&) = delete;
  TerminateOnExit& operator=(const TerminateOnExit&) = delete;
  ~TerminateOnExit() {
    process.signal(SIGTERM);
    process.wait_for(grace_s);
  }
};

}  // namespace ecoflight::test_support
