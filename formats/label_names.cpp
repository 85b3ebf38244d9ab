#include "formats/label_names.h"

#include <cerrno>
#include <climits>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "formats/input_file.h"
#include "lib/core/error.h"

namespace isotet::formats {

namespace {

std::string trimmed(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

bool is_integer(const std::string& t, long long& value) {
  if (t.empty()) return false;
  char* end = nullptr;
  errno = 0;
  value = std::strtoll(t.c_str(), &end, 10);
  return *end == '\0' && errno != ERANGE;
}

std::vector<std::string> tokens(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string t; in >> t;) out.push_back(t);
  return out;
}

}  // namespace

std::map<int, std::string> parse_label_names(const std::string& text, const std::string& name) {
  std::map<int, std::string> names;
  LineReader lines(text, name);
  const char* shape = " (expected 'LABEL NAME', e.g. '5 liver' or '5,liver')";
  for (std::string raw; lines.next(raw);) {
    const std::string line = trimmed(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::string shown = "'" + line.substr(0, 60) + "'";
    const auto separator = line.find_first_of(" \t,");
    if (separator == std::string::npos) throw FormatError(lines.where("no name after the label in " + shown + shape));
    long long label = 0;
    if (!is_integer(line.substr(0, separator), label))
      throw FormatError(lines.where("the label of " + shown + " is not an integer" + shape));
    if (label < INT_MIN || label > INT_MAX) throw FormatError(lines.where("label " + std::to_string(label) + " is out of range"));
    std::string rest = trimmed(line.substr(separator + 1));
    const auto quote = rest.find('"');
    if (quote != std::string::npos) {  // "liver", or ITK-SNAP's R G B A VIS MSH "liver"
      const auto close = rest.find('"', quote + 1);
      if (close == std::string::npos) throw FormatError(lines.where("unclosed quote in " + shown));
      rest = trimmed(rest.substr(quote + 1, close - quote - 1));
    } else {
      const std::vector<std::string> t = tokens(rest);
      long long colour = 0;
      bool slicer = t.size() == 5;  // Slicer: NAME R G B A
      for (std::size_t i = 1; slicer && i < 5; ++i) slicer = is_integer(t[i], colour) && colour >= 0 && colour <= 255;
      if (slicer) rest = t[0];
    }
    if (rest.empty()) throw FormatError(lines.where("an empty name in " + shown + shape));
    const auto [at, added] = names.emplace(int(label), rest);
    if (!added && at->second != rest)
      throw FormatError(lines.where("label " + std::to_string(label) + " is named twice ('" + at->second + "' and '" + rest + "')"));
  }
  return names;
}

std::map<int, std::string> read_label_names(const std::string& path) {
  const InputFile input = read_input(path);
  return parse_label_names(input.bytes, input.name);
}

}  // namespace isotet::formats
