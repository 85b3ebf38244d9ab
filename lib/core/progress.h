// Progress and log sinks injected by the caller: the library never prints.
#pragma once
#include <functional>
#include <string>

namespace isotet {

/// Called with a stage name and the fraction done in [0, 1]; null means silent.
using ProgressFn = std::function<void(const std::string& stage, double fraction)>;
/// Called with one line of human-readable information; null means silent.
using LogFn = std::function<void(const std::string& line)>;

inline void report(const ProgressFn& progress, const std::string& stage, double fraction) {
  if (progress) progress(stage, fraction);
}
inline void log_line(const LogFn& log, const std::string& line) {
  if (log) log(line);
}

}  // namespace isotet
