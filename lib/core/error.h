// isotet error types: the library throws these and never prints or exits;
// tools catch them once in tool_main and print one line on stderr.
#pragma once
#include <stdexcept>
#include <string>

namespace isotet {

/// Base of every error isotet throws on purpose.
struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
/// The caller's data or options are unusable (empty mask, gamma <= 0, NaN in an SDM...).
struct InputError : Error {
  using Error::Error;
};
/// A file does not follow its format (truncated, counts disagree, bad indices...).
/// Messages start with the data file's name and, for text formats, the line: "a.mesh:12: ...".
struct FormatError : Error {
  using Error::Error;
};
/// The operating system refused a read or write (missing file, closed pipe, full disk).
struct IoError : Error {
  using Error::Error;
};
/// A computation could not produce a valid result (no convergence, inverted tets left).
struct NumericalError : Error {
  using Error::Error;
};
/// Work refused up front because it would need more memory than allowed.
struct ResourceError : Error {
  using Error::Error;
};

}  // namespace isotet
