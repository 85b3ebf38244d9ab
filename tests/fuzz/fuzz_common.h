// Shared by the libFuzzer targets: feed bytes to a reader as if they came from stdin; isotet
// errors are the expected outcome for bad input, anything else (a crash, a sanitizer report,
// a hang, any uncaught std exception) is a finding. std::bad_alloc is a finding too: a reader
// must refuse an oversized declaration (ResourceError through check_allocation, before it
// allocates), so running out of memory means it allocated before checking the header.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "formats/input_file.h"
#include "lib/core/error.h"

namespace isotet::fuzz {

inline formats::InputFile stdin_input(const std::uint8_t* data, std::size_t size) {
  formats::InputFile input;
  input.path = "-";
  input.name = "<stdin>";
  input.bytes.assign(reinterpret_cast<const char*>(data), size);
  return input;
}

template <typename Reader>
int run_reader(Reader&& reader) {
  try {
    reader();
  } catch (const isotet::Error&) {
  }
  return 0;
}

}  // namespace isotet::fuzz

// Included by exactly one source per target, so this definition is unique. Readers must refuse
// oversized declarations through check_allocation (ResourceError) long before libFuzzer's
// -rss_limit_mb / malloc limit (2 GB in ./run) would report an out-of-memory finding.
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("ISOTET_MEMORY_LIMIT", "512M", 0);
  return 0;
}
