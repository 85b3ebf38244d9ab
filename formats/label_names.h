// Label name tables (`tetmesh --labels --names labels.txt`): which name each label of a
// segmentation carries, e.g. "5 liver". One entry per line; blank lines and lines starting with '#'
// are skipped. Accepted line shapes:
//   5 liver            5,liver          5<TAB>left kidney   (label, one separator, the rest)
//   5 "liver"          the name in double quotes (the quotes dropped)
//   5 255 0 0 1 1 1 "liver"             ITK-SNAP label description (IDX R G B A VIS MSH "LABEL")
//   5 liver 255 0 0 255                 3D Slicer color table (NAME R G B A, the colour dropped)
// Names keep inner spaces, lose surrounding ones and must not be empty.
// Throws FormatError "<name>:<line>: ..." for a line that is none of these (no integer label, no
// name, an unclosed quote), a label out of int range, or a label named twice with different names;
// IoError when the file cannot be read. Cost: one pass over the text.
#pragma once
#include <map>
#include <string>

namespace isotet::formats {

/// The table in `text`; `name` (the file's name) starts error messages.
std::map<int, std::string> parse_label_names(const std::string& text, const std::string& name);
/// The table in the file `path` ("-" = stdin).
std::map<int, std::string> read_label_names(const std::string& path);

}  // namespace isotet::formats
