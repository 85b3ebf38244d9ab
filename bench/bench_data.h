// The shared data as the benchmarks read it: the full dragon scan is a gzipped PLY, which OpenMesh
// cannot read, so it is inflated to a temporary file first.
#pragma once
#include <unistd.h>
#include <zlib.h>

#include <cstdio>
#include <string>
#include <vector>

#include "formats/registry.h"
#include "lib/core/error.h"
#include "lib/core/tri_mesh.h"

namespace isotet::bench {

/// The surface mesh at `path`; a .gz is inflated with zlib to a temporary .ply, read, and removed.
inline TriMesh read_surface_inflated(const std::string& path) {
  if (path.size() < 3 || path.compare(path.size() - 3, 3, ".gz") != 0) return formats::read_surface(path);
  const std::string plain = "/tmp/isotet_bench_" + std::to_string(getpid()) + ".ply";
  gzFile in = gzopen(path.c_str(), "rb");
  FILE* out = std::fopen(plain.c_str(), "wb");
  if (!in || !out) {
    if (in) gzclose(in);
    if (out) std::fclose(out);
    throw IoError(path + ": cannot inflate to " + plain);
  }
  std::vector<char> buffer(1 << 20);
  int n;
  while ((n = gzread(in, buffer.data(), int(buffer.size()))) > 0) std::fwrite(buffer.data(), 1, std::size_t(n), out);
  gzclose(in);
  std::fclose(out);
  TriMesh mesh = formats::read_surface(plain);
  std::remove(plain.c_str());
  return mesh;
}

}  // namespace isotet::bench
