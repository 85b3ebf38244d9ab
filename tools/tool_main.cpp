#include "tools/tool_main.h"

#include <unistd.h>

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>

#include "formats/atomic_output.h"
#include "formats/registry.h"
#include "lib/core/error.h"

namespace isotet::tools {

namespace {

// Set by the file validators when they fail, so run() tells a file problem (exit 1) from a
// usage error (CLI11's code).
thread_local bool g_file_problem = false;

std::string file_problem(const std::string& message) {
  g_file_problem = true;
  return message;
}

std::string existing_file(const std::string& path) {
  struct stat info {};
  if (stat(path.c_str(), &info) != 0) return file_problem(path + ": no such file");
  if (S_ISDIR(info.st_mode)) return file_problem(path + ": is a directory, not a file");
  if (access(path.c_str(), R_OK) != 0) return file_problem(path + ": cannot read (permission denied)");
  return {};
}

std::string trimmed_number(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

bool parse_double(const std::string& text, double& value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtod(text.c_str(), &end);
  return end && *end == '\0' && errno == 0;
}

std::string joined(const std::vector<std::string>& items) {
  std::string text;
  for (const std::string& item : items) text += (text.empty() ? "" : ", ") + item;
  return text;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// The first command-line word that looks like an option but names none of `app`'s, or "".
// Runs before CLI11's parse, which would otherwise take "--min-dihedal 10" as the positional
// "10" and report a missing file.
std::string first_unknown_option(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--") break;
    if (word.size() < 2 || word[0] != '-') continue;
    double number = 0;
    if (parse_double(word, number)) continue;  // a negative value, e.g. --threshold -500
    const bool long_name = word[1] == '-';
    const std::string name = long_name ? word.substr(0, word.find('=')) : word.substr(0, 2);
    const CLI::Option* option = app.get_option_no_throw(name);
    if (!option) return name;
    // The next word is this option's value even when it starts with '-' ("--view-plane -z").
    const bool value_attached = long_name ? word.find('=') != std::string::npos : word.size() > 2;
    if (option->get_type_size() != 0 && !value_attached) ++i;
  }
  return {};
}

}  // namespace

const CLI::Validator ExistingFileOrDash(
    [](std::string& path) -> std::string {
      if (path == "-") return {};
      return existing_file(path);
    },
    "FILE|-", "existing file or - for stdin");

const CLI::Validator ExistingInputFile([](std::string& path) -> std::string { return existing_file(path); }, "FILE",
                                       "existing file");

const CLI::Validator WritableOutput(
    [](std::string& path) -> std::string {
      if (path == "-" || path.empty()) return {};
      const auto slash = path.find_last_of('/');
      const std::string folder = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
      struct stat info {};
      if (stat(folder.c_str(), &info) != 0) return file_problem(path + ": cannot write: folder " + folder + " does not exist");
      if (!S_ISDIR(info.st_mode)) return file_problem(path + ": cannot write: " + folder + " is not a folder");
      if (access(folder.c_str(), W_OK) != 0) return file_problem(path + ": cannot write: no permission in " + folder);
      if (stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) return file_problem(path + ": is a folder, not a file");
      return {};
    },
    "FILE|-", "output file or - for stdout");

CLI::Validator positive() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0;
        if (!parse_double(text, value)) return "must be a number > 0 (got '" + text + "')";
        if (!(value > 0) || !std::isfinite(value)) return "must be > 0 (got " + text + ")";
        return {};
      },
      "> 0", "positive");
}

CLI::Validator finite_positive() {
  return CLI::Validator(
      [](std::string& text) {
        const double x = std::strtod(text.c_str(), nullptr);
        return std::isfinite(x) && x > 0 ? std::string() : "must be a finite number > 0, got " + text;
      },
      "> 0");
}

CLI::Validator non_negative() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0;
        if (!parse_double(text, value)) return "must be a number >= 0 (got '" + text + "')";
        if (!(value >= 0) || !std::isfinite(value)) return "must be >= 0 (got " + text + ")";
        return {};
      },
      ">= 0", "non-negative");
}

CLI::Validator number_in(double lo, double hi) {
  const std::string range = "from " + trimmed_number(lo) + " to " + trimmed_number(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        double value = 0;
        if (!parse_double(text, value)) return "must be a number " + range + " (got '" + text + "')";
        if (!(value >= lo && value <= hi)) return "must be " + range + " (got " + text + ")";
        return {};
      },
      trimmed_number(lo) + ".." + trimmed_number(hi), "number range");
}

CLI::Validator integer_in(long long lo, long long hi) {
  const std::string range = "an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        char* end = nullptr;
        errno = 0;
        const long long value = text.empty() ? 0 : std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || !end || *end != '\0' || errno != 0 || value < lo || value > hi)
          return "must be " + range + " (got " + text + ")";
        return {};
      },
      std::to_string(lo) + ".." + std::to_string(hi), "integer range");
}

CLI::Option* add_tets_option(CLI::App& app, std::size_t& tets, const std::string& description) {
  // Up to 10^12: larger counts cannot be stored; the pipeline's estimate refuses what does not fit.
  return app.add_option("--tets", tets, description)->check(integer_in(0, 1000000000000LL))->capture_default_str();
}
CLI::Option* add_levels_option(CLI::App& app, int& levels, const std::string& description) {
  return app.add_option("--levels", levels, description)->check(integer_in(0, 10))->capture_default_str();
}
CLI::Option* add_resolution_option(CLI::App& app, int& resolution, const std::string& description) {
  return app.add_option("--resolution", resolution, description)->check(integer_in(8, 4096))->capture_default_str();
}
CLI::Option* add_padding_option(CLI::App& app, int& padding, const std::string& description) {
  return app.add_option("--padding", padding, description)->check(integer_in(0, 1024))->capture_default_str();
}
CLI::Option* add_voxel_option(CLI::App& app, double& voxel, const std::string& description) {
  return app.add_option("--voxel", voxel, description)->check(positive());
}
CLI::Option* add_gamma_option(CLI::App& app, double& gamma) {
  return app.add_option("--gamma", gamma, "Weight of the quality term (> 0)")->check(positive())->capture_default_str();
}
CLI::Option* add_measure_option(CLI::App& app, std::string& measure) {
  return app.add_option("--measure", measure, "Quality regulariser: eig, log or tr")
      ->check(CLI::IsMember({"eig", "log", "tr"}))
      ->capture_default_str();
}

std::string tet_formats_text() { return joined(formats::tet_mesh_formats()); }
std::string surface_formats_text() { return joined(formats::surface_formats()); }
std::string volume_formats_text() { return joined(formats::volume_formats()); }

std::string nearest_option(const CLI::App& app, const std::string& unknown) {
  std::string best;
  std::size_t best_distance = std::size_t(-1);
  for (const CLI::Option* option : app.get_options()) {
    for (const std::string& name : option->get_lnames()) {
      const std::size_t d = edit_distance(unknown, "--" + name);
      if (d < best_distance) best_distance = d, best = "--" + name;
    }
    for (const std::string& name : option->get_snames()) {
      const std::size_t d = edit_distance(unknown, "-" + name);
      if (d < best_distance) best_distance = d, best = "-" + name;
    }
  }
  // Close enough to be a typo: at most a third of the name's letters differ.
  return best_distance <= std::max<std::size_t>(2, unknown.size() / 3) ? best : std::string();
}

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
    if (state->tty) {
      const int filled = std::clamp(percent, 0, 100) / 5;
      std::fprintf(stderr, "\r%s: %s [%s%s] %3d%%%s", name.c_str(), stage.c_str(), std::string(std::size_t(filled), '#').c_str(),
                   std::string(std::size_t(20 - filled), '.').c_str(), percent, finished ? "\n" : "");
    }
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
  g_file_problem = false;
  const std::string unknown = first_unknown_option(app_, argc, argv);
  if (!unknown.empty()) {
    const std::string near = nearest_option(app_, unknown);
    std::fprintf(stderr, "%s: unknown option %s%s (see --help)\n", name_.c_str(), unknown.c_str(),
                 near.empty() ? "" : (" (did you mean " + near + "?)").c_str());
    return int(CLI::ExitCodes::ExtrasError);
  }
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app_.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app_.exit(e);
  } catch (const CLI::ValidationError& e) {
    // A missing or unreadable input file (or an output folder that does not exist) is a file
    // problem: one line, exit 1 like every other. A value out of range is a usage error.
    if (g_file_problem) {
      std::fprintf(stderr, "%s: %s\n", name_.c_str(), e.what());
      return kExitError;
    }
    std::fprintf(stderr, "%s: %s (see --help)\n", name_.c_str(), e.what());
    return e.get_exit_code();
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
