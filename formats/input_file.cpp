#include "formats/input_file.h"

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <sys/stat.h>
#include <zlib.h>

#include <algorithm>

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

bool is_gzip(const std::string& bytes) {
  return bytes.size() >= 2 && std::uint8_t(bytes[0]) == 0x1f && std::uint8_t(bytes[1]) == 0x8b;
}

std::string gunzip(const std::string& bytes, const std::string& name, std::size_t limit) {
  z_stream z{};
  if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) throw ResourceError(name + ": cannot start gzip decoding");
  std::string out;
  std::size_t next_check = std::size_t(64) << 20;
  // The last member's trailer holds its inflated size mod 2^32: for a single-member file under
  // 4 GiB the exact size, reserved at once (no regrowth copies), unless it is beyond the limits
  // (deflate expands at most ~1032×; larger claims are ignored, as are sizes above 64 MiB, which
  // the growing check below must see first).
  if (bytes.size() >= 18 && limit == std::size_t(-1)) {
    const auto* tail = reinterpret_cast<const unsigned char*>(bytes.data() + bytes.size() - 4);
    const std::size_t claimed = std::size_t(tail[0]) | std::size_t(tail[1]) << 8 | std::size_t(tail[2]) << 16 |
                                std::size_t(tail[3]) << 24;
    if (claimed <= next_check && double(claimed) <= 1032.0 * double(bytes.size())) out.reserve(claimed);
  }
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  z.avail_in = uInt(std::min<std::size_t>(bytes.size(), std::size_t(1) << 30));
  std::size_t fed = z.avail_in;
  constexpr std::size_t kChunk = std::size_t(1) << 16;
  int status = Z_OK;
  while (out.size() < limit) {
    // Inflate straight into the string's free room (grown when full).
    const std::size_t at = out.size(), room = std::min(std::max(out.capacity() - at, kChunk), limit - at);
    out.resize(at + room);
    z.next_out = reinterpret_cast<Bytef*>(&out[at]);
    z.avail_out = uInt(std::min<std::size_t>(room, std::size_t(1) << 30));
    status = inflate(&z, Z_NO_FLUSH);
    out.resize(std::size_t(reinterpret_cast<char*>(z.next_out) - out.data()));
    if (z.avail_in == 0 && fed < bytes.size()) {  // inputs over 1 GiB: feed the next part
      const std::size_t part = std::min<std::size_t>(bytes.size() - fed, std::size_t(1) << 30);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data() + fed));
      z.avail_in = uInt(part);
      fed += part;
    }
    if (out.size() >= next_check) {
      try {
        check_allocation(double(out.size()), 2.0, name + ": inflating the gzip data");
      } catch (...) {
        inflateEnd(&z);
        throw;
      }
      next_check += std::size_t(64) << 20;
    }
    if (status == Z_STREAM_END) {
      // Another gzip member may follow (concatenated .gz files are one stream for gzip -d).
      if (z.avail_in == 0 || !is_gzip(std::string(reinterpret_cast<const char*>(z.next_in), std::min<uInt>(z.avail_in, 2)))) break;
      inflateReset(&z);
      status = Z_OK;
      continue;
    }
    if (status == Z_BUF_ERROR && z.avail_in == 0) break;  // input used up before the end
    if (status != Z_OK && status != Z_BUF_ERROR) break;
  }
  const std::string message = z.msg ? z.msg : "";
  inflateEnd(&z);
  if (out.size() >= limit) {
    out.resize(limit);
    return out;
  }
  if (status == Z_DATA_ERROR || status == Z_STREAM_ERROR || status == Z_NEED_DICT)
    throw FormatError(name + ": corrupt gzip data (" + (message.empty() ? "invalid stream" : message) + ")");
  if (status == Z_MEM_ERROR) throw ResourceError(name + ": out of memory inflating the gzip data");
  if (status != Z_STREAM_END)
    throw FormatError(name + ": truncated gzip data (the compressed stream ends after " + std::to_string(bytes.size()) +
                      " bytes, " + std::to_string(out.size()) + " inflated)");
  return out;
}

InputFile inflated(const InputFile& input) {
  if (!is_gzip(input.bytes)) return input;
  return InputFile{input.path, input.name, gunzip(input.bytes, input.name)};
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

bool is_binary_stl(const std::string& head, std::size_t total_size) {
  if (head.size() < 84) return false;
  std::uint32_t n = 0;
  for (int i = 3; i >= 0; --i) n = (n << 8) | std::uint8_t(head[std::size_t(80 + i)]);
  return n > 0 && 84 + 50 * std::uint64_t(n) == total_size;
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
  if (is_binary_stl(bytes, bytes.size())) return "stl";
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
