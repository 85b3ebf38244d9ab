// A bench peer run in a child process, so that a peer that cannot be interrupted (CGAL, TetGen)
// gets a wall-clock limit and a crash of it does not end the bench (paper, labels).
// run_in_child forks; the child runs `work` and sends back "OK " + its string, or "ERR " + the
// exception's message; the parent reads it until the child ends or `timeout` seconds pass (then
// SIGKILL). stdout and stderr are flushed before the fork (no buffered line printed twice);
// `quiet_stdout` points the child's stdout at stderr (stdout carries the bench's tables).
#pragma once
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <functional>
#include <string>

#include "bench/bench_clock.h"

namespace isotet::bench {

struct ChildOutcome {
  bool ok = false;      ///< the child finished `work` without an exception
  double seconds = 0;   ///< wall time from the fork to the child's end (or the kill)
  std::string text;     ///< ok: work's string; else the error, "timeout after N s" or how the child ended
};

inline ChildOutcome run_in_child(double timeout, const std::function<std::string()>& work, bool quiet_stdout = false) {
  ChildOutcome r;
  int fds[2];
  if (pipe(fds) != 0) {
    r.text = "pipe failed";
    return r;
  }
  std::fflush(stdout);
  std::fflush(stderr);
  const auto start = Clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    if (quiet_stdout) dup2(STDERR_FILENO, STDOUT_FILENO);
    std::string out;
    try {
      out = "OK " + work();
    } catch (const std::exception& e) {
      out = std::string("ERR ") + e.what();
    }
    const char* p = out.data();
    std::size_t left = out.size();
    while (left > 0) {
      const ssize_t n = write(fds[1], p, left);
      if (n <= 0) break;
      p += n;
      left -= std::size_t(n);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string got;
  char buf[4096];
  bool timed_out = false;
  for (;;) {
    const double left = timeout - since(start);
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd pfd{fds[0], POLLIN, 0};
    if (poll(&pfd, 1, int(std::min(left, 1.0) * 1000)) > 0) {
      const ssize_t n = read(fds[0], buf, sizeof buf);
      if (n <= 0) break;
      got.append(buf, std::size_t(n));
    }
  }
  close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  r.seconds = since(start);
  if (timed_out) {
    r.text = "timeout after " + fmt("%.0f", timeout) + " s";
  } else if (got.rfind("OK ", 0) == 0) {
    r.ok = true;
    r.text = got.substr(3);
  } else {
    r.text = !got.empty()           ? got.substr(4)
             : WIFSIGNALED(status) ? "crashed (signal " + std::to_string(WTERMSIG(status)) + ")"
                                   : "child failed (status " + std::to_string(WEXITSTATUS(status)) + ")";
  }
  return r;
}

}  // namespace isotet::bench
