// Replays fuzz inputs without libFuzzer: each argument is a file or a folder of files, fed once
// to the target's LLVMFuzzerTestOneInput. Built into the normal (and sanitizer) test build so
// the committed seeds and regression inputs in tests/fuzz/corpus/<target>/ run under ctest.
// Each input has its own time limit (ISOTET_REPLAY_TIMEOUT seconds, default 20): a hang is a
// finding named by its file, not a ctest timeout of the whole corpus.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {
const char* current_input = "";
void on_timeout(int) {  // async-signal-safe: write and _exit only
  const char head[] = "replay: TIMEOUT on ";
  (void)!write(2, head, sizeof head - 1);
  (void)!write(2, current_input, std::strlen(current_input));
  (void)!write(2, "\n", 1);
  _exit(1);
}
}  // namespace

int main(int argc, char** argv) {
  LLVMFuzzerInitialize(&argc, &argv);
  const char* limit_text = std::getenv("ISOTET_REPLAY_TIMEOUT");
  const unsigned limit = limit_text && std::atoi(limit_text) > 0 ? unsigned(std::atoi(limit_text)) : 20u;
  signal(SIGALRM, on_timeout);
  std::vector<std::filesystem::path> files;
  for (int n = 1; n < argc; ++n) {
    const std::filesystem::path arg(argv[n]);
    if (std::filesystem::is_directory(arg)) {
      for (const auto& entry : std::filesystem::directory_iterator(arg))
        if (entry.is_regular_file()) files.push_back(entry.path());
    } else {
      files.push_back(arg);
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "replay: no inputs given\n");
    return 1;
  }
  for (const auto& file : files) {
    std::ifstream in(file, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "replay: cannot read %s\n", file.c_str());
      return 1;
    }
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", file.c_str(), bytes.size());
    current_input = file.c_str();
    alarm(limit);
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    alarm(0);
  }
  std::printf("replay: %zu inputs, no crash\n", files.size());
  return 0;
}
