#pragma once
// Runs a program (no shell) and captures its stdout, stderr and exit status
// separately, for the CLI tests. posix_spawn + pipes read concurrently with
// poll(), so a child that fills one pipe while we wait on the other cannot
// deadlock; a timeout kills the child (SIGKILL) and reports it.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

extern char** environ;

namespace testing_cmd {

struct CommandResult {
  int exit_code = -1;       ///< the child's exit status; -1 if it did not exit normally
  int term_signal = 0;      ///< the signal that ended it, 0 if none
  bool timed_out = false;   ///< killed because it ran past the timeout
  std::string spawn_error;  ///< non-empty when the program could not be started
  std::string out;          ///< everything written to stdout
  std::string err;          ///< everything written to stderr

  /// "exit 2" / "signal 11" / "timed out" plus the start of stderr, for messages.
  std::string describe() const {
    std::string s = !spawn_error.empty() ? "spawn failed: " + spawn_error
                    : timed_out          ? "timed out"
                    : term_signal        ? "signal " + std::to_string(term_signal)
                                         : "exit " + std::to_string(exit_code);
    if (!err.empty()) s += "; stderr: " + err.substr(0, 2000);
    return s;
  }
};

struct CommandOptions {
  double timeout_s = 120;              ///< wall-clock limit
  std::string stdin_data;              ///< written to the child's stdin, which is then closed
  std::vector<std::string> extra_env;  ///< "NAME=value" entries added to the environment
};

/// Options with only a timeout (designated initializers warn under -Wextra).
inline CommandOptions with_timeout(double seconds) {
  CommandOptions o;
  o.timeout_s = seconds;
  return o;
}

/// Runs argv[0] (a path; PATH is searched when it has no '/') with the
/// arguments exactly as given.
inline CommandResult run_command(const std::vector<std::string>& argv, const CommandOptions& opt = {}) {
  CommandResult r;
  if (argv.empty()) {
    r.spawn_error = "empty argv";
    return r;
  }
  int out_pipe[2], err_pipe[2], in_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0 || pipe2(err_pipe, O_CLOEXEC) != 0 || pipe2(in_pipe, O_CLOEXEC) != 0) {
    r.spawn_error = std::string("pipe: ") + std::strerror(errno);
    return r;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in_pipe[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);

  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<std::string> env_store;
  for (char** e = environ; *e; ++e) env_store.emplace_back(*e);
  for (const std::string& e : opt.extra_env) env_store.push_back(e);
  std::vector<char*> envp;
  for (std::string& e : env_store) envp.push_back(e.data());
  envp.push_back(nullptr);

  pid_t pid = -1;
  const bool search = argv[0].find('/') == std::string::npos;
  int rc = search ? posix_spawnp(&pid, argv[0].c_str(), &fa, nullptr, args.data(), envp.data())
                  : posix_spawn(&pid, argv[0].c_str(), &fa, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  close(in_pipe[0]);
  close(out_pipe[1]);
  close(err_pipe[1]);
  if (rc != 0) {
    r.spawn_error = argv[0] + ": " + std::strerror(rc);
    close(in_pipe[1]);
    close(out_pipe[0]);
    close(err_pipe[0]);
    return r;
  }

  // A child that exits without reading its stdin must not kill us with SIGPIPE.
  struct sigaction ign {
  }, old_pipe{};
  ign.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ign, &old_pipe);

  int in_fd = in_pipe[1];
  size_t in_done = 0;
  if (opt.stdin_data.empty()) {
    close(in_fd);
    in_fd = -1;
  } else {
    fcntl(in_fd, F_SETFL, O_NONBLOCK);
  }
  int fds[2] = {out_pipe[0], err_pipe[0]};
  std::string* sinks[2] = {&r.out, &r.err};
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(opt.timeout_s * 1000));
  char buf[65536];
  while (fds[0] >= 0 || fds[1] >= 0 || in_fd >= 0) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      r.timed_out = true;
      kill(pid, SIGKILL);
      break;
    }
    pollfd p[3];
    int n = 0, which[3];
    for (int k = 0; k < 2; ++k)
      if (fds[k] >= 0) {
        p[n] = {fds[k], POLLIN, 0};
        which[n++] = k;
      }
    if (in_fd >= 0) {
      p[n] = {in_fd, POLLOUT, 0};
      which[n++] = 2;
    }
    const int ready = poll(p, nfds_t(n), static_cast<int>(std::min<int64_t>(left.count(), 1000)));
    if (ready < 0 && errno != EINTR) break;
    for (int k = 0; k < n && ready > 0; ++k) {
      if (!p[k].revents) continue;
      if (which[k] == 2) {
        const ssize_t w = write(in_fd, opt.stdin_data.data() + in_done, opt.stdin_data.size() - in_done);
        if (w > 0) in_done += size_t(w);
        if (w < 0 && errno != EAGAIN && errno != EINTR) in_done = opt.stdin_data.size();  // EPIPE: child closed it
        if (in_done == opt.stdin_data.size()) {
          close(in_fd);
          in_fd = -1;
        }
        continue;
      }
      const ssize_t got = read(p[k].fd, buf, sizeof buf);
      if (got > 0) {
        sinks[which[k]]->append(buf, size_t(got));
      } else if (got == 0 || (errno != EINTR && errno != EAGAIN)) {
        close(fds[which[k]]);
        fds[which[k]] = -1;
      }
    }
  }
  for (int k = 0; k < 2; ++k)
    if (fds[k] >= 0) close(fds[k]);
  if (in_fd >= 0) close(in_fd);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  sigaction(SIGPIPE, &old_pipe, nullptr);
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.term_signal = WTERMSIG(status);
  return r;
}

/// Hex SHA-256 of a file by coreutils' sha256sum (independent of libgeom's).
inline std::string sha256sum(const std::string& path) {
  CommandResult r = run_command({"sha256sum", "-b", path});
  if (r.exit_code != 0 || r.out.size() < 64) return "sha256sum failed: " + r.describe();
  return r.out.substr(0, 64);
}

}  // namespace testing_cmd
