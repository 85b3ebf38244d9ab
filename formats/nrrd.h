// NRRD volumes (.nrrd attached, .nhdr + detached data) through teem (libteem-dev):
// uint8/int8/uint16/int16/uint32/int32/float/double, raw or gzip, either endianness,
// space origin / space directions / spacings.
#pragma once
#include <string>

#include "formats/input_file.h"
#include "lib/core/volume.h"

namespace isotet::formats {

/// A 3-D scalar NRRD. A 2-D image, a non-scalar (vector/RGB) volume or an unknown type is a FormatError.
Volume read_nrrd(const InputFile& input);
/// Writes `volume.type` samples (rounded and clamped for integer types), gzip-encoded when `gzip`,
/// with space "3D-right-handed", space origin and space directions from the grid.
/// LPS/RAS spaces are read as given: coordinates are not converted between them.
void write_nrrd(const std::string& path, const Volume& volume, bool gzip = true);

}  // namespace isotet::formats
