#include "formats/input_file.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>

#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

InputFile read_input(const std::string& path) {
  InputFile input;
  input.path = path;
  input.name = path == "-" ? "<stdin>" : path;
  FILE* file = path == "-" ? stdin : std::fopen(path.c_str(), "rb");
  if (!file) throw IoError(input.name + ": cannot open: " + std::strerror(errno));
  struct stat info {};
  if (fstat(fileno(file), &info) == 0 && S_ISDIR(info.st_mode)) {
    if (file != stdin) std::fclose(file);
    throw IoError(input.name + ": is a directory, not a file");
  }
  if (fstat(fileno(file), &info) == 0 && S_ISREG(info.st_mode) && info.st_size > 0) {
    check_allocation(double(info.st_size), 1.0, input.name + ": reading the file");
    input.bytes.reserve(std::size_t(info.st_size));
  }
  char buffer[1 << 16];
  std::size_t got = 0;
  while ((got = std::fread(buffer, 1, sizeof buffer, file)) > 0) {
    input.bytes.append(buffer, got);
    if (input.bytes.size() % (std::size_t(64) << 20) < sizeof buffer)
      check_allocation(double(input.bytes.size()), 2.0, input.name + ": reading the input");
  }
  const bool failed = std::ferror(file);
  const int saved_errno = errno;
  if (file != stdin) std::fclose(file);
  if (failed) throw IoError(input.name + ": read error: " + std::strerror(saved_errno));
  return input;
}

std::string file_extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  for (auto& c : base) c = char(std::tolower(static_cast<unsigned char>(c)));
  bool gz = false;
  if (base.size() > 3 && base.compare(base.size() - 3, 3, ".gz") == 0) {
    gz = true;
    base.resize(base.size() - 3);
  }
  const auto dot = base.find_last_of('.');
  if (dot == std::string::npos) return gz ? "gz" : "";
  return base.substr(dot + 1) + (gz ? ".gz" : "");
}

std::string sniff_format(const std::string& bytes) {
  auto starts = [&](const char* magic) { return bytes.compare(0, std::strlen(magic), magic) == 0; };
  if (starts("NRRD000")) return "nrrd";
  if (starts("# vtk DataFile")) return "vtk";
  if (starts("ply")) return "ply";
  if (starts("glTF")) return "glb";
  if (starts("OFF") || starts("COFF") || starts("NOFF")) return "off";
  if (starts("solid") || starts("\x1f\x8b")) {
    if (starts("\x1f\x8b")) return "gzip";
    return "stl";
  }
  if (bytes.size() >= 348) {
    // NIfTI-1: sizeof_hdr 348 and magic "n+1\0" at offset 344; NIfTI-2: sizeof_hdr 540, magic at 4.
    if (bytes.compare(344, 3, "n+1") == 0 || bytes.compare(344, 3, "ni1") == 0) return "nifti";
    if (bytes.compare(4, 3, "n+2") == 0) return "nifti";
  }
  // Medit: keywords may follow comments/blank lines; look at the first non-comment token.
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    while (pos < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    if (pos < bytes.size() && bytes[pos] == '#') {
      while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      continue;
    }
    break;
  }
  if (bytes.compare(pos, 20, "MeshVersionFormatted") == 0) return "medit";
  if (bytes.compare(pos, 1, "{") == 0) return "gltf";
  if (bytes.compare(pos, 2, "v ") == 0 || bytes.compare(pos, 2, "o ") == 0 || bytes.compare(pos, 7, "mtllib ") == 0)
    return "obj";
  return "";
}

bool LineReader::next(std::string& line) {
  if (pos_ >= bytes_.size()) return false;
  const std::size_t end = bytes_.find('\n', pos_);
  const std::size_t stop = end == std::string::npos ? bytes_.size() : end;
  line.assign(bytes_, pos_, stop - pos_);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  pos_ = end == std::string::npos ? bytes_.size() : end + 1;
  ++line_;
  return true;
}

std::string LineReader::where(const std::string& message) const {
  return name_ + ":" + std::to_string(line_) + ": " + message;
}

}  // namespace isotet::formats
