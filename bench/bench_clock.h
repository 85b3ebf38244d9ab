// Timing and number formatting shared by the benchmarks that print tables (paper, cgal_peer,
// cgal_mesh3): wall seconds since a time point, process CPU seconds, printf-style one-number format.
#pragma once
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>

namespace isotet::bench {

using Clock = std::chrono::steady_clock;

inline double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// CPU seconds of the whole process (all threads).
inline double cpu_now() { return double(std::clock()) / CLOCKS_PER_SEC; }

inline std::string fmt(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

}  // namespace isotet::bench
