// libFuzzer target for the command lines of every tool: the input is turned into an argv and
// the tool's main (isotet::tools::*_main, ISOTET_TOOL_MAIN in tools/tool_main.h) runs in-process on tiny inputs.
//
// Input: tokens separated by '\n' or '\0'. If the first token names a tool ("tetmesh",
// "mesh-convert", ...) that tool runs with the other tokens as arguments; otherwise the first
// byte picks the tool and every token is an argument. At most 32 tokens of 200 bytes.
//
// The tools run in a scratch folder made at start-up (the working directory during a run):
// in/ holds small inputs (copies of samples/ files plus a few generated ones: ico.off/.obj/
// .ply/.stl, mask.nrrd), outputs land beside them; an input with a token containing '/' other
// than "in/NAME", or "..", is skipped so nothing outside the scratch folder is ever written.
// stdin and stdout are /dev/null; stderr (the tools' messages) is discarded by ./run
// (-close_fd_mask=2) and kept by the ctest replay.
// ISOTET_MEMORY_LIMIT=8M and OMP_NUM_THREADS=1 keep every accepted run small and fast.
//
// A finding: a crash, a sanitizer report, a leak, a hang (-timeout), an exception escaping the
// tool, an exit code outside {0, 1, 2, 100..127}, or a temporary output file left behind.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>


namespace fs = std::filesystem;

// Defined by ISOTET_TOOL_MAIN in tools/*.cpp (linked from the isotet_tools library).
namespace isotet::tools {
int candidate_bcc_main(int argc, char** argv);
int compress_main(int argc, char** argv);
int mesh_convert_main(int argc, char** argv);
int quality_report_main(int argc, char** argv);
int sdm_from_mask_main(int argc, char** argv);
int sdm_from_mesh_main(int argc, char** argv);
int sdm_from_shape_main(int argc, char** argv);
int tetmesh_main(int argc, char** argv);
}  // namespace isotet::tools

namespace {

struct ToolEntry {
  const char* name;
  int (*main)(int, char**);
};

const ToolEntry kTools[] = {
    {"candidate-bcc", isotet::tools::candidate_bcc_main},   {"compress", isotet::tools::compress_main},
    {"mesh-convert", isotet::tools::mesh_convert_main},     {"quality-report", isotet::tools::quality_report_main},
    {"sdm-from-mask", isotet::tools::sdm_from_mask_main},   {"sdm-from-mesh", isotet::tools::sdm_from_mesh_main},
    {"sdm-from-shape", isotet::tools::sdm_from_shape_main}, {"tetmesh", isotet::tools::tetmesh_main},
};
constexpr std::size_t kToolCount = sizeof kTools / sizeof kTools[0];

fs::path g_work;                               // scratch folder (cwd)
std::map<std::string, std::string> g_inputs;  // in/NAME -> bytes

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void put(const std::string& name, const std::string& bytes) {
  std::ofstream out(g_work / "in" / name, std::ios::binary | std::ios::trunc);
  out << bytes;
  if (!out) {
    std::fprintf(stderr, "fuzz_cli: cannot write %s\n", name.c_str());
    std::abort();
  }
}

// An icosahedron of radius 1 (20 triangles, outward), in the text surface formats.
std::string icosahedron(const std::string& format) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0, s = 1.0 / std::sqrt(1.0 + t * t);
  const double v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                           {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  const int f[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                        {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                        {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  std::string out;
  char line[160];
  if (format == "off") out = "OFF\n12 20 0\n";
  if (format == "ply")
    out = "ply\nformat ascii 1.0\nelement vertex 12\nproperty float x\nproperty float y\nproperty float z\n"
          "element face 20\nproperty list uchar int vertex_indices\nend_header\n";
  if (format == "stl") {
    out = "solid ico\n";
    for (const auto& tri : f) {
      out += "facet normal 0 0 0\nouter loop\n";
      for (int k : tri) {
        std::snprintf(line, sizeof line, "vertex %.9g %.9g %.9g\n", v[k][0] * s, v[k][1] * s, v[k][2] * s);
        out += line;
      }
      out += "endloop\nendfacet\n";
    }
    return out + "endsolid ico\n";
  }
  for (const auto& p : v) {
    std::snprintf(line, sizeof line, "%s%.9g %.9g %.9g\n", format == "obj" ? "v " : "", p[0] * s, p[1] * s, p[2] * s);
    out += line;
  }
  for (const auto& tri : f) {
    if (format == "obj")
      std::snprintf(line, sizeof line, "f %d %d %d\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
    else
      std::snprintf(line, sizeof line, "3 %d %d %d\n", tri[0], tri[1], tri[2]);
    out += line;
  }
  return out;
}

// A 16^3 uint8 mask of a ball of radius 5 voxels (label 1) with a cube corner of label 2.
std::string mask_nrrd() {
  std::string out =
      "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 16 16 16\nspacings: 0.5 0.5 0.5\nencoding: raw\n\n";
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const double dx = x - 7.5, dy = y - 7.5, dz = z - 7.5;
        char c = dx * dx + dy * dy + dz * dz <= 25 ? 1 : 0;
        if (x >= 11 && x <= 13 && y >= 11 && y <= 13 && z >= 11 && z <= 13) c = 2;
        out += c;
      }
  return out;
}

void restore_inputs() {
  for (const auto& [name, bytes] : g_inputs) {
    const fs::path path = g_work / "in" / name;
    std::error_code ec;
    if (fs::is_regular_file(path, ec) && fs::file_size(path, ec) == bytes.size() && slurp(path) == bytes) continue;
    put(name, bytes);  // overwritten on request (-o in/NAME): legal, but the next run needs it
  }
}

// Removes the outputs of the last run; a temporary file left behind (AtomicOutput's
// ".NAME.tmp-XXXXXX", not a name the command line asked for) is a finding.
void clean_outputs(const std::vector<std::string>& tokens) {
  std::vector<fs::path> found;
  for (const auto& entry : fs::recursive_directory_iterator(g_work)) found.push_back(entry.path());
  for (const fs::path& path : found) {
    const std::string name = path.filename().string();
    bool asked = false;
    for (const std::string& token : tokens) asked = asked || token.find(name) != std::string::npos;
    if (name.find(".tmp-") != std::string::npos && !asked) {
      std::fprintf(stderr, "fuzz_cli: temporary output left behind: %s\n", path.c_str());
      std::abort();
    }
  }
  for (const auto& entry : fs::directory_iterator(g_work)) {
    const std::string name = entry.path().filename().string();
    if (name == "in" || name == "tmp") continue;
    fs::remove_all(entry.path());
  }
  // Anything a tool wrote into in/ (a new name there) goes too.
  for (const auto& entry : fs::directory_iterator(g_work / "in"))
    if (!g_inputs.count(entry.path().filename().string())) fs::remove_all(entry.path());
}

bool safe_token(const std::string& token) {
  if (token.find("..") != std::string::npos) return false;
  // '/' only as "in/NAME" (possibly after "--opt="), never leading (absolute).
  std::size_t from = 0;
  while (true) {
    const std::size_t slash = token.find('/', from);
    if (slash == std::string::npos) return true;
    if (slash < 2 || token.compare(slash - 2, 3, "in/") != 0) return false;
    if (slash >= 3 && token[slash - 3] != '=' && token[slash - 3] != ',') return false;
    from = slash + 1;
  }
}

void remove_work() {
  std::error_code ec;
  if (!g_work.empty()) fs::remove_all(g_work, ec);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  setenv("ISOTET_MEMORY_LIMIT", "8M", 1);
  setenv("OMP_NUM_THREADS", "1", 1);
  std::string pattern = (fs::temp_directory_path() / "isotet-fuzz-cli-XXXXXX").string();
  if (!mkdtemp(pattern.data())) {
    std::perror("fuzz_cli: mkdtemp");
    std::abort();
  }
  g_work = pattern;
  std::atexit(remove_work);
  fs::create_directories(g_work / "in");
  fs::create_directories(g_work / "tmp");
  setenv("TMPDIR", (g_work / "tmp").c_str(), 1);  // temps of stdout outputs
  const fs::path samples = ISOTET_SAMPLES_DIR;
  for (const char* file : {"meshes/cube6.vtk", "meshes/cube6.mesh", "meshes/two_tets_edge.vtk",
                           "meshes/cube2_surface.vtk", "meshes/bcc_block.vtk", "meshes/small_box_sdm.nrrd",
                           "tetgen/cube.1.node", "tetgen/cube.1.ele", "tetgen/cube.1.face", "tetgen/cube.poly"}) {
    const std::string bytes = slurp(samples / file);
    if (bytes.empty()) {
      std::fprintf(stderr, "fuzz_cli: missing sample %s\n", file);
      std::abort();
    }
    g_inputs[fs::path(file).filename().string()] = bytes;
  }
  for (const char* format : {"off", "obj", "ply", "stl"}) g_inputs[std::string("ico.") + format] = icosahedron(format);
  g_inputs["mask.nrrd"] = mask_nrrd();
  for (const auto& [name, bytes] : g_inputs) put(name, bytes);
  const int null_fd = open("/dev/null", O_RDWR);
  if (null_fd < 0 || dup2(null_fd, STDIN_FILENO) < 0 || dup2(null_fd, STDOUT_FILENO) < 0) {
    std::perror("fuzz_cli: /dev/null");
    std::abort();
  }
  close(null_fd);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0 || size > 4096) return 0;
  std::vector<std::string> tokens(1);
  for (std::size_t i = 0; i < size; ++i) {
    const char c = char(data[i]);
    if (c == '\n' || c == '\0') {
      tokens.emplace_back();
      continue;
    }
    tokens.back() += c;
    if (tokens.back().size() > 200 || tokens.size() > 32) return 0;
  }
  if (!tokens.empty() && tokens.back().empty()) tokens.pop_back();  // a trailing newline
  if (tokens.empty()) return 0;
  for (const std::string& token : tokens)
    if (!safe_token(token)) return 0;

  std::size_t tool = kToolCount;
  for (std::size_t t = 0; t < kToolCount; ++t)
    if (tokens[0] == kTools[t].name) tool = t;
  if (tool == kToolCount)
    tool = data[0] % kToolCount;
  else
    tokens.erase(tokens.begin());

  std::vector<std::string> storage;
  storage.push_back(kTools[tool].name);
  storage.insert(storage.end(), tokens.begin(), tokens.end());
  std::vector<char*> argv;
  for (std::string& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);

  // In the scratch folder for the run only: libFuzzer and the replay read their inputs from
  // the caller's folder between runs.
  const int caller_dir = open(".", O_RDONLY | O_DIRECTORY);
  if (caller_dir < 0 || chdir(g_work.c_str()) != 0) {
    std::perror("fuzz_cli: chdir");
    std::abort();
  }
  const int code = kTools[tool].main(int(storage.size()), argv.data());  // an escaping exception is a finding
  std::fflush(stdout);
  if (fchdir(caller_dir) != 0) std::abort();
  close(caller_dir);
  if (!(code == 0 || code == 1 || code == 2 || (code >= 100 && code <= 127))) {
    std::fprintf(stderr, "fuzz_cli: %s returned exit code %d\n", kTools[tool].name, code);
    std::abort();
  }
  clean_outputs(tokens);
  restore_inputs();
  return 0;
}
