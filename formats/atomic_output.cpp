#include "formats/atomic_output.h"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <vector>
#include <sys/stat.h>

#include "lib/core/error.h"

namespace isotet::formats {

namespace {

// Live temp paths, kept in fixed storage so the signal handler can unlink them safely.
constexpr int kMaxLiveTemps = 16;
constexpr int kMaxPath = 4096;
char g_live_temps[kMaxLiveTemps][kMaxPath];
volatile sig_atomic_t g_live_used[kMaxLiveTemps];
std::mutex g_live_mutex;

void register_temp(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_live_mutex);
  for (int slot = 0; slot < kMaxLiveTemps; ++slot)
    if (!g_live_used[slot] && path.size() < kMaxPath) {
      std::memcpy(g_live_temps[slot], path.c_str(), path.size() + 1);
      g_live_used[slot] = 1;
      return;
    }
}

void unregister_temp(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_live_mutex);
  for (int slot = 0; slot < kMaxLiveTemps; ++slot)
    if (g_live_used[slot] && path == g_live_temps[slot]) g_live_used[slot] = 0;
}

extern "C" void remove_temps_and_exit(int signal_number) {
  for (int slot = 0; slot < kMaxLiveTemps; ++slot)
    if (g_live_used[slot]) unlink(g_live_temps[slot]);
  _exit(128 + signal_number);
}

std::string make_temp_beside(const std::string& target, const std::string& suffix) {
  std::string dir, base;
  if (target == "-") {
    const char* tmpdir = std::getenv("TMPDIR");
    dir = tmpdir && *tmpdir ? std::string(tmpdir) + "/" : "/tmp/";
    base = "isotet-stdout";
  } else {
    const auto slash = target.find_last_of('/');
    dir = slash == std::string::npos ? "" : target.substr(0, slash + 1);
    base = slash == std::string::npos ? target : target.substr(slash + 1);
  }
  std::string pattern = dir + "." + base + ".tmp-XXXXXX" + suffix;
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  // SIGINT/SIGTERM wait until the new file is registered: arriving between mkstemps and
  // register_temp they left it behind (seen by hardening:output_safety on a loaded machine).
  sigset_t interrupts, previous;
  sigemptyset(&interrupts);
  sigaddset(&interrupts, SIGINT);
  sigaddset(&interrupts, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &interrupts, &previous);
  const int fd = mkstemps(buffer.data(), int(suffix.size()));
  const int error = errno;
  if (fd >= 0) {
    close(fd);
    register_temp(buffer.data());
  }
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  if (fd < 0)
    throw IoError((target == "-" ? std::string("stdout") : target) + ": cannot create a temporary file: " +
                  std::strerror(error));
  return std::string(buffer.data());
}

}  // namespace

AtomicOutput::AtomicOutput(const std::string& path) : target_(path) {
  if (target_.empty()) throw IoError("output path is empty");
}

AtomicOutput::~AtomicOutput() {
  if (!committed_ && !temp_.empty()) {
    std::remove(temp_.c_str());
    unregister_temp(temp_);
  }
}

std::ostream& AtomicOutput::stream() {
  if (stream_) return *stream_;
  if (!temp_.empty()) throw std::logic_error("AtomicOutput: stream() after temp_path()");
  if (to_stdout()) {
    auto memory = std::make_unique<std::ostringstream>(std::ios::binary);
    memory_ = memory.get();
    stream_ = std::move(memory);
  } else {
    temp_ = make_temp_beside(target_, "");
    auto file = std::make_unique<std::ofstream>(temp_, std::ios::binary | std::ios::trunc);
    if (!*file) throw IoError(target_ + ": cannot write: " + std::strerror(errno));
    stream_ = std::move(file);
  }
  return *stream_;
}

const std::string& AtomicOutput::temp_path(const std::string& suffix) {
  if (stream_) throw std::logic_error("AtomicOutput: temp_path() after stream()");
  if (temp_.empty()) temp_ = make_temp_beside(target_, suffix);
  return temp_;
}

void write_stdout(const char* data, std::size_t size) {
  while (size > 0) {
    const ssize_t wrote = ::write(STDOUT_FILENO, data, size);
    if (wrote < 0) {
      if (errno == EINTR) continue;
      throw IoError(std::string("stdout: write failed: ") +
                    (errno == EPIPE ? "broken pipe (the reader closed it)" : std::strerror(errno)));
    }
    data += wrote;
    size -= std::size_t(wrote);
  }
}

void AtomicOutput::commit() {
  if (committed_) return;
  const std::string shown = to_stdout() ? "stdout" : target_;
  if (stream_) {
    stream_->flush();
    if (!*stream_) throw IoError(shown + ": write failed: " + std::strerror(errno));
    if (memory_) {
      const std::string data = memory_->str();
      write_stdout(data.data(), data.size());
      committed_ = true;
      return;
    }
    static_cast<std::ofstream&>(*stream_).close();
    if (!*stream_) throw IoError(shown + ": write failed: " + std::strerror(errno));
  }
  if (temp_.empty()) throw std::logic_error("AtomicOutput: commit() with nothing written");
  if (to_stdout()) {
    FILE* file = std::fopen(temp_.c_str(), "rb");
    if (!file) throw IoError("stdout: cannot reopen staged output: " + std::string(std::strerror(errno)));
    char buffer[1 << 16];
    std::size_t got;
    try {
      while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) write_stdout(buffer, got);
    } catch (...) {
      std::fclose(file);
      throw;
    }
    std::fclose(file);
    std::remove(temp_.c_str());
  } else {
    // Keep the permissions a normal file would get (mkstemp creates 0600).
    const mode_t mask = umask(0);
    umask(mask);
    chmod(temp_.c_str(), 0666 & ~mask);
    if (std::rename(temp_.c_str(), target_.c_str()) != 0)
      throw IoError(target_ + ": cannot rename the finished file into place: " + std::strerror(errno));
  }
  unregister_temp(temp_);
  committed_ = true;
}

void install_output_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = remove_temps_and_exit;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

}  // namespace isotet::formats
