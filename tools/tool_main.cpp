#include "tools/tool_main.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>

#include "formats/atomic_output.h"
#include "lib/core/error.h"

namespace isotet::tools {

const CLI::Validator ExistingFileOrDash(
    [](std::string& path) -> std::string {
      if (path == "-") return {};
      return CLI::ExistingFile(path);
    },
    "FILE|-", "existing file or - for stdin");

Tool::Tool(const std::string& name, const std::string& description, const std::string& example)
    : name_(name), app_(description, name) {
  app_.set_version_flag("--version", "isotet 0.1.0");
  app_.add_flag("-q,--quiet", quiet_, "No progress or log on stderr");
  app_.footer("Example:\n  " + example +
              "\n\nExit status: 0 success; 1 error (one line on stderr); 2 a requested quality gate failed;\n"
              "100-127 command-line usage error.");
}

ProgressFn Tool::progress() const {
  if (quiet_) return nullptr;
  // Shared state so copies of the callback throttle together.
  struct State {
    std::string stage;
    int last_percent = -1;
    std::chrono::steady_clock::time_point last_time;
    bool tty = isatty(STDERR_FILENO);
  };
  auto state = std::make_shared<State>();
  const std::string name = name_;
  return [state, name](const std::string& stage, double fraction) {
    const auto now = std::chrono::steady_clock::now();
    const int percent = int(fraction * 100.0 + 0.5);
    const bool new_stage = stage != state->stage;
    const bool finished = fraction >= 1.0;
    if (!new_stage && !finished && (percent == state->last_percent || now - state->last_time < std::chrono::milliseconds(500)))
      return;
    if (!new_stage && finished && state->last_percent == 100) return;
    state->stage = stage;
    state->last_percent = percent;
    state->last_time = now;
    if (state->tty)
      std::fprintf(stderr, "\r%s: %s %3d%%%s", name.c_str(), stage.c_str(), percent, finished ? "\n" : "");
    else
      std::fprintf(stderr, "%s: %s %d%%\n", name.c_str(), stage.c_str(), percent);
    std::fflush(stderr);
  };
}

LogFn Tool::log() const {
  if (quiet_) return nullptr;
  const std::string name = name_;
  return [name](const std::string& line) { std::fprintf(stderr, "%s: %s\n", name.c_str(), line.c_str()); };
}

int Tool::run(int argc, char** argv, const std::function<int()>& body) {
  formats::install_output_signal_handlers();
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app_.exit(e);
  } catch (const CLI::ValidationError& e) {
    // A missing or unreadable input file is bad input: one line, exit 1 like every other.
    std::fprintf(stderr, "%s: %s\n", name_.c_str(), e.what());
    return kExitError;
  } catch (const CLI::ParseError& e) {
    // Usage errors keep CLI11's own exit codes (100-127) but say it in one line.
    std::fprintf(stderr, "%s: %s (see --help)\n", name_.c_str(), e.what());
    return e.get_exit_code();
  }
  try {
    return body();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: out of memory\n", name_.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", name_.c_str(), e.what());
  }
  return kExitError;
}

}  // namespace isotet::tools
