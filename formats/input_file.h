// Reading a whole input (a file or stdin) into memory, and sniffing its format.
#pragma once
#include <cstddef>
#include <string>

namespace isotet::formats {

/// The bytes of one input and the names to use for it.
struct InputFile {
  std::string path;   ///< path as given; "-" for stdin
  std::string name;   ///< name for messages: the path, or "<stdin>"
  std::string bytes;  ///< the whole content
  bool from_stdin() const { return path == "-"; }
};

/// Reads `path` ("-" = stdin) completely. Throws IoError "<name>: cannot open: <reason>"
/// and ResourceError if the input is larger than the memory limit allows.
InputFile read_input(const std::string& path);

/// Lower-case extension without the dot, ignoring a trailing ".gz" only when `keep_gz` is false:
/// "a/b.nii.gz" -> "nii.gz" (keep_gz) ; "x.VTK" -> "vtk".
std::string file_extension(const std::string& path);

/// Format name from magic bytes: "nrrd", "vtk", "medit", "ply", "glb", "gltf", "nifti", "off",
/// "stl" (ASCII, or binary by is_binary_stl), "obj", or "" if unknown. Gzip data is "gzip".
std::string sniff_format(const std::string& bytes);

/// True if `head` (the first bytes of an input of `total_size` bytes) is a binary STL: a 32-bit
/// triangle count n at offset 80 with 84 + 50·n == total_size (binary STL has no magic).
bool is_binary_stl(const std::string& head, std::size_t total_size);

/// True if `bytes` start with the gzip magic 1f 8b.
bool is_gzip(const std::string& bytes);

/// Inflates gzip `bytes` (one or more members) of the input called `name`. At most `limit`
/// output bytes are produced (the rest is not inflated; no error): pass a small limit to sniff
/// the content. Without a limit the growing output is checked against the memory limit every
/// 64 MiB (twice its size, for the reader that follows), so a gzip bomb is refused with
/// ResourceError "<name>: inflating the gzip data would need N GiB, ..." after inflating at
/// most half the limit. Throws FormatError "<name>: truncated gzip data (...)" or
/// "<name>: corrupt gzip data (...)". zlib, about 300 MB/s of output.
std::string gunzip(const std::string& bytes, const std::string& name, std::size_t limit = std::size_t(-1));

/// `input` with its bytes inflated when they are gzip (else `input` itself), the path kept.
InputFile inflated(const InputFile& input);

/// A small helper for text readers: splits into lines and tracks the line number for messages.
class LineReader {
 public:
  LineReader(const std::string& bytes, const std::string& name) : bytes_(bytes), name_(name) {}
  /// Next line without its end-of-line; false at the end of the input.
  bool next(std::string& line);
  int line_number() const { return line_; }
  /// "<name>:<line>: <message>", for FormatError.
  std::string where(const std::string& message) const;
  std::size_t offset() const { return pos_; }
  void seek(std::size_t offset) { pos_ = offset; }

 private:
  const std::string& bytes_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

}  // namespace isotet::formats
