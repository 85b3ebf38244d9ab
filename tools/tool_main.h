// What every isotet tool shares: CLI11 set-up, -q, --version, progress on stderr,
// the one catch that turns an error into one line on stderr and exit status 1.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "lib/core/progress.h"

namespace isotet::tools {

/// Exit codes, documented in every --help: 0 success, 1 error (message printed; also a missing
/// input file or an output folder that does not exist), 2 a requested quality gate failed (the
/// tool itself ran correctly), 100-127 command-line usage errors (CLI11's codes: 105 a value out of
/// range or not allowed, 109 an unknown option or extra argument, 106 a required one missing).
constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitGateFailed = 2;

/// Accepts "-" (stdin) or an existing file; CLI::ExistingFile alone rejects "-". A failure is a
/// file problem: exit 1, not a usage code.
extern const CLI::Validator ExistingFileOrDash;
/// An existing file (not "-"); a failure exits 1.
extern const CLI::Validator ExistingInputFile;
/// An output path ("-" = stdout) whose folder exists and is writable, checked at parse time so a
/// bad -o fails before the work; a failure exits 1.
extern const CLI::Validator WritableOutput;

/// Validators with messages in words ("must be > 0", "must be an integer from 0 to 10"), unlike
/// CLI11's PositiveNumber/Range whose messages print the type's limits. Failures are usage errors
/// (CLI11's code 105).
CLI::Validator positive();
/// A finite number > 0, its message "must be a finite number > 0, got TEXT" (--max-error, --max-error-voxels).
CLI::Validator finite_positive();
CLI::Validator non_negative();
CLI::Validator number_in(double lo, double hi);
CLI::Validator integer_in(long long lo, long long hi);

/// Options several tools share, with one range each (the same in every tool that has them).
CLI::Option* add_tets_option(CLI::App& app, std::size_t& tets, const std::string& description);
CLI::Option* add_levels_option(CLI::App& app, int& levels, const std::string& description);
CLI::Option* add_resolution_option(CLI::App& app, int& resolution, const std::string& description);
CLI::Option* add_padding_option(CLI::App& app, int& padding, const std::string& description);
CLI::Option* add_voxel_option(CLI::App& app, double& voxel, const std::string& description);
CLI::Option* add_gamma_option(CLI::App& app, double& gamma);
CLI::Option* add_measure_option(CLI::App& app, std::string& measure);

/// "vtk, vtk-ascii, mesh, ..." from formats/registry (the single source of the format lists).
std::string tet_formats_text();
std::string surface_formats_text();
std::string volume_formats_text();

/// The known option of `app` nearest to `unknown` by edit distance ("" if none is close).
std::string nearest_option(const CLI::App& app, const std::string& unknown);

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
  /// Adds -v/--verbose (more log lines: per-iteration detail); false unless given.
  void add_verbose() { app_.add_flag("-v,--verbose", verbose_, "Log every step (e.g. each solver iteration)"); }
  bool verbose() const { return verbose_ && !quiet_; }
  /// Parses the command line, then runs `body`; returns the process exit code.
  int run(int argc, char** argv, const std::function<int()>& body);

 private:
  std::string name_;
  CLI::App app_;
  bool quiet_ = false;
  bool verbose_ = false;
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
