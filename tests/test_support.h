// Helpers shared by the format tests: private temp folders, whole-file reads and writes,
// stdin-like inputs and capturing what a writer sends to stdout.
#pragma once
#include <doctest/doctest.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "formats/input_file.h"
#include "lib/core/error.h"

namespace isotet::test {

/// True in the sanitizer build (-DISOTET_SANITIZE=ON, 5-10x slower): the slowest algorithmic
/// tests check fewer samples or one variant there, so the CI run stays in its time budget. The
/// Release suite always runs them in full; memory errors show up on any of the variants.
#ifdef ISOTET_SANITIZER_BUILD
inline constexpr bool kSanitizerBuild = true;
#else
inline constexpr bool kSanitizerBuild = false;
#endif

/// A fresh temp folder per test case, removed with its files at the end.
struct TempDir {
  std::string path;
  explicit TempDir(const std::string& tag = "test") {
    const char* base = std::getenv("TMPDIR");
    std::string pattern = std::string(base && *base ? base : "/tmp") + "/isotet-" + tag + "-XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    REQUIRE(mkdtemp(buffer.data()) != nullptr);
    path = buffer.data();
  }
  ~TempDir() { std::system(("rm -rf '" + path + "'").c_str()); }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string file(const std::string& name) const { return path + "/" + name; }
};

inline void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  REQUIRE(out.good());
}

inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Deterministic corruption of file bytes for the readers' robustness tests (a 64-bit LCG, so
/// every run tests the same inputs).
class Corruptor {
 public:
  explicit Corruptor(std::uint64_t seed, std::string alphabet = "0123456789 -\n#")
      : state_(seed), alphabet_(std::move(alphabet)) {}
  /// A pseudo-random number in 0..n-1.
  std::uint64_t next(std::uint64_t n) {
    state_ = state_ * 6364136223846793005ull + 1442695040888963407ull;
    return (state_ >> 33) % n;
  }
  /// One edit at a random place of non-empty bytes: cut there, a random byte, or a character
  /// of the alphabet (digits, blank, minus, newline, '#' by default).
  void edit(std::string& bytes) {
    if (bytes.empty()) return;
    const std::size_t at = next(bytes.size());
    switch (next(3)) {
      case 0: bytes.resize(at); break;
      case 1: bytes[at] = char(next(256)); break;
      default: bytes[at] = alphabet_[next(alphabet_.size())]; break;
    }
  }

 private:
  std::uint64_t state_;
  std::string alphabet_;
};

/// Counts how reads of corrupted bytes end: a valid result, an isotet::Error, or anything else
/// (a finding). Use: `outcomes.run([&] { read(bytes).validate("x"); });`.
struct ReadOutcomes {
  int read = 0, refused = 0, other = 0;
  template <typename Read>
  void run(Read&& read_and_validate) {
    try {
      read_and_validate();
      ++read;
    } catch (const isotet::Error&) {
      ++refused;
    } catch (...) {
      ++other;
    }
  }
};

/// The what() of the exception `run` throws, or "(no exception)".
inline std::string first_message(const std::function<void()>& run) {
  try {
    run();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

/// The line a test prints when it cannot run for lack of ../shared/data (a checkout without the
/// project's data folder). ctest counts a test whose output holds it as skipped
/// (SKIP_REGULAR_EXPRESSION in tests/CMakeLists.txt), never as passed.
inline constexpr const char* kSkipMarker = "isotet-test-skipped";

/// Path of `relative` under ISOTET_SHARED_DATA_DIR, or "" after printing
/// "isotet-test-skipped: <path> is missing ..." when it is absent; the caller returns at once:
/// `const std::string path = shared_data_or_skip("x/y.nii.gz"); if (path.empty()) return;`.
inline std::string shared_data_or_skip(const std::string& relative) {
  const std::string path = std::string(ISOTET_SHARED_DATA_DIR) + "/" + relative;
  if (access(path.c_str(), R_OK) == 0) return path;
  // As one std::string: doctest prints a const char* operand as a pointer.
  const std::string line = std::string(kSkipMarker) + ": " + path +
                           " is missing (the project's ../shared/data, not in a clone; set -DISOTET_SHARED_DATA=<folder> to run this test)";
  MESSAGE(line);
  return "";
}

inline formats::InputFile stdin_input(const std::string& bytes) { return formats::InputFile{"-", "<stdin>", bytes}; }

/// Runs `run` with file descriptor 1 redirected to `path`; returns what it wrote.
inline std::string capture_stdout(const std::string& path, const std::function<void()>& run) {
  std::fflush(stdout);
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  REQUIRE(fd >= 0);
  const int saved = dup(1);
  dup2(fd, 1);
  close(fd);
  try {
    run();
  } catch (...) {
    dup2(saved, 1);
    close(saved);
    throw;
  }
  std::fflush(stdout);
  dup2(saved, 1);
  close(saved);
  return file_bytes(path);
}

}  // namespace isotet::test
