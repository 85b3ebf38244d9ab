// What every isotet tool shares: CLI11 set-up, -q, --version, progress on stderr,
// the one catch that turns an error into one line on stderr and exit status 1.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "lib/core/progress.h"

namespace isotet::tools {

/// Exit codes, documented in every --help: 0 success, 1 error (message printed; also a missing
/// input file), 2 a requested quality gate failed (the tool itself ran correctly), 100-127
/// command-line usage errors (CLI11's codes).
constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitGateFailed = 2;

/// Accepts "-" (stdin) or an existing file; CLI::ExistingFile alone rejects "-".
extern const CLI::Validator ExistingFileOrDash;

class Tool {
 public:
  /// `example` is appended to --help as a copy-paste line.
  Tool(const std::string& name, const std::string& description, const std::string& example);
  CLI::App& app() { return app_; }
  const std::string& name() const { return name_; }
  bool quiet() const { return quiet_; }
  /// Progress to stderr ("tool: stage 42%"), or null under -q.
  ProgressFn progress() const;
  /// Log lines to stderr ("tool: ..."), or null under -q.
  LogFn log() const;
  /// Parses the command line, then runs `body`; returns the process exit code.
  int run(int argc, char** argv, const std::function<int()>& body);

 private:
  std::string name_;
  CLI::App app_;
  bool quiet_ = false;
};

}  // namespace isotet::tools

/// `ISOTET_TOOL_MAIN(foo_bar) { ...body using argc, argv... }` in tools/foo_bar.cpp defines
/// isotet::tools::foo_bar_main, returning the exit code (never calling exit()); the build
/// (isotet_add_tool) adds the process main() calling it, and tests/fuzz/fuzz_cli.cpp calls it
/// in-process with fuzzed command lines.
#define ISOTET_TOOL_MAIN(stem)                                      \
  namespace isotet::tools {                                         \
  int stem##_main(int argc, char** argv);                           \
  }                                                                 \
  int isotet::tools::stem##_main(int argc, char** argv)
