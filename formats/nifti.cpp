// NIfTI-1/2 through niftilib (nifti2_io): the header is read first and checked (shape, type,
// memory, bytes present), then the samples are read through znzlib. The samples are read here
// rather than by nifti_image_load because that one silently replaces NaN/inf floats by 0 and
// reports a short read only as -1; here a short read is a FormatError giving both byte counts
// and NaN stays NaN (Volume::validate rejects it where it matters).
#include "formats/nifti.h"

#include <nifti2_io.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "formats/atomic_output.h"
#include "lib/core/error.h"
#include "lib/core/memory_limit.h"

namespace isotet::formats {

namespace {

// Largest ratio of uncompressed to compressed size deflate can reach (about 1032:1).
constexpr double kMaxDeflateRatio = 1100.0;

struct NimDeleter {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NimPtr = std::unique_ptr<nifti_image, NimDeleter>;

// niftilib trusts dim[0]: nifti_convert_n2hdr2nim loops over dim[1..dim[0]] of an 8-entry array,
// a stack overflow for a NIfTI-2 header with dim[0] > 7 (found by fuzz_nifti). Check dim[0] in
// the raw header (its first 540 bytes, inflated when gzip) before niftilib sees it: 1..7 in the
// byte order sizeof_hdr gives. Headers that are not NIfTI-1/2 by sizeof_hdr are left to niftilib.
void check_raw_dim0(const InputFile& input, bool gz) {
  unsigned char head[540] = {};
  std::size_t have = 0;
  if (gz) {
    z_stream z{};
    if (inflateInit2(&z, 16 + MAX_WBITS) != Z_OK) throw ResourceError(input.name + ": cannot start gzip decoding");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(input.bytes.data()));
    z.avail_in = uInt(std::min<std::size_t>(input.bytes.size(), 1u << 30));
    z.next_out = head;
    z.avail_out = sizeof head;
    int status = Z_OK;
    while (z.avail_out > 0 && status == Z_OK) status = inflate(&z, Z_NO_FLUSH);
    have = sizeof head - z.avail_out;
    inflateEnd(&z);
  } else {
    have = std::min(input.bytes.size(), sizeof head);
    std::memcpy(head, input.bytes.data(), have);
  }
  auto u32 = [&](std::size_t at, bool swap) {
    std::uint32_t v = 0;
    for (int b = 0; b < 4; ++b) v |= std::uint32_t(head[at + (swap ? 3 - b : b)]) << (8 * b);
    return v;
  };
  auto u16 = [&](std::size_t at, bool swap) {
    return std::uint16_t(swap ? (head[at] << 8) | head[at + 1] : head[at] | (head[at + 1] << 8));
  };
  auto i64 = [&](std::size_t at, bool swap) {
    std::uint64_t v = 0;
    for (int b = 0; b < 8; ++b) v |= std::uint64_t(head[at + (swap ? 7 - b : b)]) << (8 * b);
    return std::int64_t(v);
  };
  if (have < 348) return;
  // The byte order is the one in which sizeof_hdr reads 348 or 540 (niftilib swaps by it).
  std::int64_t dim0 = 0;
  bool found = false;
  for (const bool swap : {false, true}) {
    if (u32(0, swap) == 348) {
      dim0 = std::int16_t(u16(40, swap));
      found = true;
      break;
    }
    if (u32(0, swap) == 540) {
      if (have < 540) return;
      dim0 = i64(16, swap);
      found = true;
      break;
    }
  }
  if (found && (dim0 < 1 || dim0 > 7))
    throw FormatError(input.name + ": invalid NIfTI header: dim[0] is " + std::to_string(dim0) + ", must be 1..7");
}

bool ends_with(const std::string& text, const std::string& tail) {
  return text.size() >= tail.size() && text.compare(text.size() - tail.size(), tail.size(), tail) == 0;
}

// A temp copy of input bytes for niftilib, which reads files by name only; removed on scope exit.
class TempCopy {
 public:
  TempCopy(const InputFile& input, const std::string& suffix) {
    const char* tmpdir = std::getenv("TMPDIR");
    std::string pattern = std::string(tmpdir && *tmpdir ? tmpdir : "/tmp") + "/isotet-nifti-XXXXXX" + suffix;
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    const int fd = mkstemps(buffer.data(), int(suffix.size()));
    if (fd < 0) throw IoError(input.name + ": cannot create a temporary file: " + std::strerror(errno));
    path_ = buffer.data();
    std::size_t done = 0;
    while (done < input.bytes.size()) {
      const ssize_t wrote = ::write(fd, input.bytes.data() + done, input.bytes.size() - done);
      if (wrote < 0 && errno == EINTR) continue;
      if (wrote <= 0) {
        const int saved = errno;
        close(fd);
        throw IoError(input.name + ": cannot write a temporary copy: " + std::strerror(saved));
      }
      done += std::size_t(wrote);
    }
    if (close(fd) != 0) throw IoError(input.name + ": cannot write a temporary copy: " + std::strerror(errno));
  }
  ~TempCopy() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  TempCopy(const TempCopy&) = delete;
  TempCopy& operator=(const TempCopy&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

bool type_of(int datatype, ScalarType& type) {
  switch (datatype) {
    case DT_UINT8: type = ScalarType::UInt8; return true;
    case DT_INT8: type = ScalarType::Int8; return true;
    case DT_UINT16: type = ScalarType::UInt16; return true;
    case DT_INT16: type = ScalarType::Int16; return true;
    case DT_UINT32: type = ScalarType::UInt32; return true;
    case DT_INT32: type = ScalarType::Int32; return true;
    case DT_FLOAT32: type = ScalarType::Float32; return true;
    case DT_FLOAT64: type = ScalarType::Float64; return true;
    default: return false;
  }
}

int datatype_of(ScalarType type) {
  switch (type) {
    case ScalarType::UInt8: return DT_UINT8;
    case ScalarType::Int8: return DT_INT8;
    case ScalarType::UInt16: return DT_UINT16;
    case ScalarType::Int16: return DT_INT16;
    case ScalarType::UInt32: return DT_UINT32;
    case ScalarType::Int32: return DT_INT32;
    case ScalarType::Float32: return DT_FLOAT32;
    case ScalarType::Float64: return DT_FLOAT64;
  }
  return DT_FLOAT64;
}

// assign() from the typed range converts without first zero-filling the (large) vector.
template <typename T>
void copy_values(const void* data, std::size_t count, double slope, double inter, std::vector<double>& values) {
  const T* typed = static_cast<const T*>(data);
  values.assign(typed, typed + count);
  if (slope != 1.0 || inter != 0.0)
    for (double& v : values) v = v * slope + inter;
}

// Rounds and clamps to T's range for integer T (NaN -> 0); plain conversion for floats.
template <typename T>
void convert_values(const std::vector<double>& values, void* data) {
  T* out = static_cast<T*>(data);
  for (std::size_t n = 0; n < values.size(); ++n) {
    double v = values[n];
    if constexpr (std::numeric_limits<T>::is_integer) {
      if (std::isnan(v)) v = 0;
      v = std::round(std::clamp(v, double(std::numeric_limits<T>::lowest()), double(std::numeric_limits<T>::max())));
    }
    out[n] = T(v);
  }
}

std::string size_text(const nifti_image* nim) {
  std::string text;
  for (int d = 1; d <= std::clamp(int(nim->dim[0]), 1, 7); ++d)
    text += (d > 1 ? "x" : "") + std::to_string(nim->dim[d]);
  return text;
}

std::string datatype_name(int datatype) {
  std::string name = nifti_datatype_to_string(datatype);
  if (name.compare(0, 11, "NIFTI_TYPE_") == 0) name.erase(0, 11);
  if (name.compare(0, 3, "DT_") == 0) name.erase(0, 3);
  return name;
}

// Reads exactly `bytes` sample bytes at the data offset; returns how many were read.
std::size_t read_samples(const nifti_image* nim, void* data, std::size_t bytes) {
  znzFile file = znzopen(nim->iname, "rb", nifti_is_gzfile(nim->iname));
  if (znz_isnull(file)) return 0;
  std::size_t got = 0;
  znzseek(file, nim->iname_offset, SEEK_SET);  // fseek returns 0, gzseek the new offset
  if (znztell(file) == nim->iname_offset) {
    char* out = static_cast<char*>(data);
    while (got < bytes) {
      const std::size_t chunk = std::min<std::size_t>(bytes - got, std::size_t(1) << 30);
      const std::size_t n = znzread(out + got, 1, chunk, file);
      got += n;
      if (n < chunk) break;
    }
  }
  znzclose(file);
  return got;
}

Eigen::Matrix4d to_eigen(const nifti_dmat44& m) {
  Eigen::Matrix4d out;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out(r, c) = m.m[r][c];
  return out;
}

}  // namespace

Volume read_nifti(const InputFile& input) {
  if (input.bytes.empty()) throw FormatError(input.name + ": file is empty");
  nifti_set_debug_level(0);  // niftilib reports on stderr otherwise; failures become FormatErrors here
  const bool gz = is_gzip(input.bytes);
  if (!gz && input.bytes.size() < 348)
    throw FormatError(input.name + ": too short for a NIfTI header (" + std::to_string(input.bytes.size()) +
                      " bytes, a header needs 348)");

  // 1. Header. niftilib opens files by name and needs a NIfTI extension: copy stdin (and
  //    named files with other extensions) to a temp file.
  std::string lower = input.path;
  for (auto& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
  const bool usable_name = !input.from_stdin() && (ends_with(lower, ".nii") || ends_with(lower, ".nii.gz") ||
                                                   ends_with(lower, ".hdr") || ends_with(lower, ".hdr.gz"));
  std::unique_ptr<TempCopy> copy;
  if (!usable_name) copy = std::make_unique<TempCopy>(input, gz ? ".nii.gz" : ".nii");
  const std::string path = usable_name ? input.path : copy->path();
  check_raw_dim0(input, gz);
  NimPtr nim(nifti_image_read(path.c_str(), 0));
  if (!nim) throw FormatError(input.name + ": not a readable NIfTI file (bad or truncated header)");

  // 2. Shape: 3-D, or 4-D..7-D with trailing sizes of 1.
  const int declared = int(nim->dim[0]);
  if (declared <= 2)
    throw FormatError(input.name + ": is a " + std::to_string(std::max(declared, 1)) + "-D image (sizes " +
                      size_text(nim.get()) + "), not a 3-D volume");
  for (int d = 4; d <= std::min(declared, 7); ++d)
    if (nim->dim[d] != 1)
      throw FormatError(input.name + ": is a " + std::to_string(declared) + "-D image (sizes " + size_text(nim.get()) +
                        "); only single 3-D volumes are read");
  for (const std::int64_t n : {nim->nx, nim->ny, nim->nz})
    if (n < 1 || n > std::numeric_limits<int>::max())
      throw FormatError(input.name + ": invalid size " + std::to_string(n) + " in " + size_text(nim.get()));

  // 3. Type, memory, bytes present.
  ScalarType type{};
  if (!type_of(nim->datatype, type))
    throw FormatError(input.name + ": unsupported datatype " + std::to_string(nim->datatype) + " (" +
                      datatype_name(nim->datatype) + ")");
  const double voxels = double(nim->nx) * double(nim->ny) * double(nim->nz);
  check_allocation(voxels, double(nim->nbyper) + sizeof(double),
                   input.name + ": a " + size_text(nim.get()) + " " + scalar_type_name(type) + " volume");
  const std::size_t data_bytes = std::size_t(nim->nvox) * std::size_t(nim->nbyper);
  struct stat info {};
  if (!nim->iname || stat(nim->iname, &info) != 0)
    throw FormatError(input.name + ": cannot find the image data file" +
                      (nim->iname ? std::string(" ") + nim->iname : std::string()));
  const bool data_gz = nifti_is_gzfile(nim->iname);
  const double present = double(info.st_size) - (data_gz ? 0.0 : double(nim->iname_offset));
  if (data_gz ? present * kMaxDeflateRatio + 4096.0 < double(data_bytes) : present < double(data_bytes))
    throw FormatError(input.name + ": truncated: the header declares " + size_text(nim.get()) + " " +
                      scalar_type_name(type) + " samples (" + std::to_string(data_bytes) + " bytes) but the file has " +
                      (data_gz ? "only " : "") + std::to_string(std::int64_t(std::max(present, 0.0))) +
                      (data_gz ? " compressed bytes" : " data bytes"));

  // 4. Samples, byte-swapped to this machine's order.
  std::unique_ptr<char[]> raw(new char[data_bytes]);  // uninitialised: every byte is read or we throw
  const std::size_t got = read_samples(nim.get(), raw.get(), data_bytes);
  if (got != data_bytes)
    throw FormatError(input.name + ": truncated: expected " + std::to_string(data_bytes) + " data bytes, read " +
                      std::to_string(got));
  if (nim->swapsize > 1 && nim->byteorder != nifti_short_order())
    nifti_swap_Nbytes(nim->nvox, nim->swapsize, raw.get());

  // 5. Values, with scl_slope/scl_inter when they say something.
  double slope = 1.0, inter = 0.0;
  if (nim->scl_slope != 0 && std::isfinite(nim->scl_slope) && std::isfinite(nim->scl_inter) &&
      !(nim->scl_slope == 1.0 && nim->scl_inter == 0.0)) {
    slope = nim->scl_slope;
    inter = nim->scl_inter;
  }
  Volume volume;
  volume.grid.size = {int(nim->nx), int(nim->ny), int(nim->nz)};
  // Scaled samples are no longer of the disk type: keep them as floats when written back.
  const bool scaled = slope != 1.0 || inter != 0.0;
  volume.type = scaled && type != ScalarType::Float64 ? ScalarType::Float32 : type;
  const std::size_t count = volume.grid.sample_count();
  switch (type) {
    case ScalarType::UInt8: copy_values<std::uint8_t>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::Int8: copy_values<std::int8_t>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::UInt16: copy_values<std::uint16_t>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::Int16: copy_values<std::int16_t>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::UInt32: copy_values<std::uint32_t>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::Int32: copy_values<std::int32_t>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::Float32: copy_values<float>(raw.get(), count, slope, inter, volume.values); break;
    case ScalarType::Float64: copy_values<double>(raw.get(), count, slope, inter, volume.values); break;
  }

  // 6. Geometry: sform, else qform, else diag(pixdim). World coordinates stay NIfTI's (RAS mm).
  Eigen::Matrix4d xyz = Eigen::Matrix4d::Identity();
  if (nim->sform_code > 0) {
    xyz = to_eigen(nim->sto_xyz);
  } else if (nim->qform_code > 0) {
    xyz = to_eigen(nim->qto_xyz);
  } else {
    for (int a = 0; a < 3; ++a) {
      const double d = std::abs(nim->pixdim[a + 1]);
      xyz(a, a) = d > 0 && std::isfinite(d) ? d : 1.0;
    }
  }
  if (!xyz.allFinite()) throw FormatError(input.name + ": the sform/qform is not finite");
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d column = xyz.block<3, 1>(0, a);
    const double norm = column.norm();
    if (!(norm > 0))
      throw FormatError(input.name + ": the " + (nim->sform_code > 0 ? "sform" : "qform") + " maps axis " +
                        std::to_string(a) + " to a zero vector");
    volume.grid.spacing[a] = norm;
    volume.grid.directions.col(a) = column / norm;
  }
  volume.grid.origin = xyz.block<3, 1>(0, 3);
  return volume;
}

void write_nifti(const std::string& path, const Volume& volume) {
  const std::string shown = path == "-" ? "stdout" : path;
  const Grid& grid = volume.grid;
  if (volume.values.size() != grid.sample_count() || grid.sample_count() == 0)
    throw InputError(shown + ": cannot write a volume of " + std::to_string(volume.values.size()) +
                     " samples for a " + std::to_string(grid.size[0]) + "x" + std::to_string(grid.size[1]) + "x" +
                     std::to_string(grid.size[2]) + " grid");
  // NIfTI-1 stores sizes as int16. (niftilib 3.0.1 would switch to NIfTI-2 but then overwrites
  // the header with the data, so refuse instead.)
  if (std::max({grid.size[0], grid.size[1], grid.size[2]}) > 32767)
    throw InputError(shown + ": a " + std::to_string(grid.size[0]) + "x" + std::to_string(grid.size[1]) + "x" +
                     std::to_string(grid.size[2]) + " grid does not fit NIfTI-1 (at most 32767 samples per axis); "
                     "write NRRD instead");
  nifti_set_debug_level(0);

  // 1. Image with samples in the target type.
  const std::int64_t dims[8] = {3, grid.size[0], grid.size[1], grid.size[2], 1, 1, 1, 1};
  NimPtr nim(nifti_make_new_nim(dims, datatype_of(volume.type), 1));
  if (!nim) throw ResourceError(shown + ": cannot allocate the NIfTI image");
  switch (volume.type) {
    case ScalarType::UInt8: convert_values<std::uint8_t>(volume.values, nim->data); break;
    case ScalarType::Int8: convert_values<std::int8_t>(volume.values, nim->data); break;
    case ScalarType::UInt16: convert_values<std::uint16_t>(volume.values, nim->data); break;
    case ScalarType::Int16: convert_values<std::int16_t>(volume.values, nim->data); break;
    case ScalarType::UInt32: convert_values<std::uint32_t>(volume.values, nim->data); break;
    case ScalarType::Int32: convert_values<std::int32_t>(volume.values, nim->data); break;
    case ScalarType::Float32: convert_values<float>(volume.values, nim->data); break;
    case ScalarType::Float64: convert_values<double>(volume.values, nim->data); break;
  }

  // 2. Geometry: sform = [directions * diag(spacing) | origin], the qform its rigid part.
  const Eigen::Matrix3d index_to_world = grid.index_to_world();
  nifti_dmat44 sform{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) sform.m[r][c] = index_to_world(r, c);
    sform.m[r][3] = grid.origin[r];
  }
  sform.m[3][3] = 1.0;
  nim->sto_xyz = sform;
  nim->sto_ijk = nifti_dmat44_inverse(sform);
  nim->sform_code = NIFTI_XFORM_SCANNER_ANAT;
  double dx = 0, dy = 0, dz = 0;
  nifti_dmat44_to_quatern(sform, &nim->quatern_b, &nim->quatern_c, &nim->quatern_d, &nim->qoffset_x,
                          &nim->qoffset_y, &nim->qoffset_z, &dx, &dy, &dz, &nim->qfac);
  nim->qform_code = NIFTI_XFORM_SCANNER_ANAT;
  nim->qto_xyz = nifti_quatern_to_dmat44(nim->quatern_b, nim->quatern_c, nim->quatern_d, nim->qoffset_x,
                                         nim->qoffset_y, nim->qoffset_z, grid.spacing[0], grid.spacing[1],
                                         grid.spacing[2], nim->qfac);
  nim->qto_ijk = nifti_dmat44_inverse(nim->qto_xyz);
  nim->dx = nim->pixdim[1] = grid.spacing[0];
  nim->dy = nim->pixdim[2] = grid.spacing[1];
  nim->dz = nim->pixdim[3] = grid.spacing[2];
  nim->xyz_units = NIFTI_UNITS_MM;

  // 3. Write to the temp file (its suffix picks gzip or not), then move it into place.
  AtomicOutput out(path);
  const bool gzip = path != "-" && file_extension(path) == "nii.gz";
  const std::string& temp = out.temp_path(gzip ? ".nii.gz" : ".nii");
  if (nifti_set_filenames(nim.get(), temp.c_str(), 0, 1) != 0)
    throw IoError(shown + ": niftilib refused the file name " + temp);
  nim->nifti_type = NIFTI_FTYPE_NIFTI1_1;  // after the names, which reset it
  znzFile file = nifti_image_write_hdr_img(nim.get(), 3, "wb");  // 1 = write data, 2 = leave open
  if (znz_isnull(file)) throw IoError(shown + ": write failed");
  if (znzclose(file) != 0) throw IoError(shown + ": write failed: " + std::strerror(errno));
  out.commit();
}

}  // namespace isotet::formats
