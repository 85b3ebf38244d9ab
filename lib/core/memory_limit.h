// Refuse allocations that would exhaust memory before making them.
#pragma once
#include <cstddef>
#include <string>

namespace isotet {

/// Bytes isotet allows one data structure to take: the ISOTET_MEMORY_LIMIT environment
/// variable (bytes, or with a K/M/G suffix) if set, else 80% of the machine's physical memory.
std::size_t memory_limit_bytes();

/// Throws ResourceError "<what> would need N GiB, more than the M GiB allowed" when
/// count * bytes_each exceeds the limit (overflow-safe).
void check_allocation(double count, double bytes_each, const std::string& what);

}  // namespace isotet
