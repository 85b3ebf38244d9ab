// NIfTI-1 and NIfTI-2 volumes (.nii, .nii.gz) through niftilib (libnifti2-dev).
// World coordinates from the sform (preferred, when sform_code > 0) or the qform.
#pragma once
#include <string>

#include "formats/input_file.h"
#include "lib/core/volume.h"

namespace isotet::formats {

/// scl_slope/scl_inter are applied. The sform/qform's 3x3 part is split into directions (unit
/// columns) and spacing; the translation is the origin.
Volume read_nifti(const InputFile& input);
/// NIfTI-1, sform_code = qform_code = 1 (scanner), gzip when the name ends in .gz.
/// Grids over 32767 samples along an axis do not fit NIfTI-1: InputError (use NRRD).
void write_nifti(const std::string& path, const Volume& volume);

}  // namespace isotet::formats
