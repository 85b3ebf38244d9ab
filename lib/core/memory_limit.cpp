#include "lib/core/memory_limit.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "lib/core/error.h"

namespace isotet {

std::size_t memory_limit_bytes() {
  if (const char* env = std::getenv("ISOTET_MEMORY_LIMIT")) {
    char* end = nullptr;
    double value = std::strtod(env, &end);
    if (end && *end) {
      switch (*end) {
        case 'K': case 'k': value *= 1024.0; break;
        case 'M': case 'm': value *= 1024.0 * 1024.0; break;
        case 'G': case 'g': value *= 1024.0 * 1024.0 * 1024.0; break;
        default: break;
      }
    }
    if (value > 0) return static_cast<std::size_t>(value);
  }
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return std::size_t(8) << 30;
  return static_cast<std::size_t>(0.8 * double(pages) * double(page_size));
}

void check_allocation(double count, double bytes_each, const std::string& what) {
  const double need = count * bytes_each;
  const double limit = double(memory_limit_bytes());
  if (!(need <= limit)) {  // also catches NaN
    char buffer[256];
    std::snprintf(buffer, sizeof buffer, "%s would need %.1f GiB, more than the %.1f GiB allowed",
                  what.c_str(), need / double(1u << 30), limit / double(1u << 30));
    throw ResourceError(buffer);
  }
}

}  // namespace isotet
