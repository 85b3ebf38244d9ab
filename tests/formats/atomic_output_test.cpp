#include "formats/atomic_output.h"

#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "lib/core/error.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using isotet::formats::AtomicOutput;

namespace {

using isotet::test::file_bytes;

std::size_t entries(const fs::path& dir) {
  return std::size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

}  // namespace

TEST_CASE("atomic_output: nothing appears at the target until commit") {
  const isotet::test::TempDir temp("atomic-commit");  // removed at the end of the case
  const fs::path dir = temp.path;
  const fs::path target = dir / "out.txt";
  {
    AtomicOutput out(target.string());
    out.stream() << "hello";
    CHECK_FALSE(fs::exists(target));
    out.commit();
  }
  CHECK(file_bytes(target) == "hello");
  CHECK(entries(dir) == 1);  // no temp file left
}

TEST_CASE("atomic_output: an existing file survives an abandoned write") {
  const isotet::test::TempDir temp("atomic-abandon");  // removed at the end of the case
  const fs::path dir = temp.path;
  const fs::path target = dir / "out.txt";
  std::ofstream(target) << "old";
  try {
    AtomicOutput out(target.string());
    out.stream() << "half of the new data";
    throw isotet::InputError("writer failed");
  } catch (const isotet::InputError&) {
  }
  CHECK(file_bytes(target) == "old");
  CHECK(entries(dir) == 1);
}

TEST_CASE("atomic_output: library writers get a temp path with the extension they need") {
  const isotet::test::TempDir temp("atomic-temp_path");  // removed at the end of the case
  const fs::path dir = temp.path;
  const fs::path target = dir / "volume.nii.gz";
  {
    AtomicOutput out(target.string());
    const std::string temp = out.temp_path(".nii.gz");
    CHECK(temp.size() > 7);
    CHECK(temp.compare(temp.size() - 7, 7, ".nii.gz") == 0);
    CHECK(fs::path(temp).parent_path() == dir);
    std::ofstream(temp) << "data";
    out.commit();
  }
  CHECK(file_bytes(target) == "data");
  CHECK(entries(dir) == 1);
}

TEST_CASE("atomic_output: a folder that does not exist is an IoError naming the target") {
  CHECK_THROWS_WITH_AS(
      [] {
        AtomicOutput out("/nonexistent-isotet-dir/x.vtk");
        out.stream();
      }(),
      doctest::Contains("/nonexistent-isotet-dir/x.vtk"), isotet::IoError);
}
