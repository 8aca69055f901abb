// output/result_kind: what a file holds, from files written by the writers
// themselves (a run file, a bode file) and by hand (other HDF5, text, nothing).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <hdf5.h>

#include "output/hdf5_writer.hpp"
#include "output/result_kind.hpp"
#include "tests/temp_dir.hpp"

namespace test_result_kind {  // this file's own scope in a unity batch (tests/CMakeLists.txt)

namespace fs = std::filesystem;
using namespace pztsim::output;

namespace {

struct TempDir : pztsim::test_util::TempDir {
  TempDir() : pztsim::test_util::TempDir("kind") {}
};

FileInfo info() {
  FileInfo i;
  i.scenario_yaml = "name: t\n";
  i.scenario_file = "t.yaml";
  return i;
}

/// A run file with one run that failed before its first sample (an empty trace).
void write_run_file(const fs::path& p) {
  RunRecord r;
  r.id = "nsc__step_500nm";
  r.controller = "nsc";
  r.controller_type = "nsc";
  r.case_name = "step_500nm";
  r.status = "failed";
  r.failure = "internal";
  r.message = "failed before the first sample";
  write_hdf5(p, info(), {r});
}

void write_bode_file(const fs::path& p) {
  BodeRecord b;
  b.input = "plant.u (m)";
  b.output = "plant.y (m)";
  b.operating_point = "rest";
  b.linearized.f_hz = {1.0, 10.0};
  b.linearized.mag_db = {0.0, -3.0};
  b.linearized.phase_deg = {-1.0, -45.0};
  b.linearized.description = "test";
  write_bode_hdf5(p, info(), b);
}

/// An HDF5 file with the given top-level groups, and a dataset `runs_data` that is
/// not a group.
void write_plain_hdf5(const fs::path& p, std::initializer_list<const char*> groups, bool runs_dataset = false) {
  const hid_t f = H5Fcreate(p.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  for (const char* g : groups) {
    const hid_t id = H5Gcreate2(f, g, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(id, 0);
    H5Gclose(id);
  }
  if (runs_dataset) {
    const hsize_t n = 1;
    const hid_t sp = H5Screate_simple(1, &n, nullptr);
    const hid_t ds = H5Dcreate2(f, "runs", H5T_NATIVE_DOUBLE, sp, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(ds, 0);
    H5Dclose(ds);
    H5Sclose(sp);
  }
  H5Fclose(f);
}

TEST(ResultKind, ARunFileIsRuns) {
  TempDir d;
  write_run_file(d / "run.h5");
  EXPECT_EQ(result_file_kind(d / "run.h5"), "runs");
}

TEST(ResultKind, ABodeFileIsBode) {
  TempDir d;
  write_bode_file(d / "bode.h5");
  EXPECT_EQ(result_file_kind(d / "bode.h5"), "bode");
}

TEST(ResultKind, OtherHdf5FilesAreOtherAndRunsWinOverBode) {
  TempDir d;
  write_plain_hdf5(d / "empty.h5", {});
  EXPECT_EQ(result_file_kind(d / "empty.h5"), "other");
  write_plain_hdf5(d / "foo.h5", {"foo"});
  EXPECT_EQ(result_file_kind(d / "foo.h5"), "other");
  // /runs must be a group: a dataset of that name is not a run file.
  write_plain_hdf5(d / "runs_dataset.h5", {}, true);
  EXPECT_EQ(result_file_kind(d / "runs_dataset.h5"), "other");
  write_plain_hdf5(d / "both.h5", {"bode", "runs"});
  EXPECT_EQ(result_file_kind(d / "both.h5"), "runs");
}

TEST(ResultKind, NoFileOrNotHdf5IsEmptyAndNothingIsCreated) {
  TempDir d;
  EXPECT_EQ(result_file_kind(d / "missing.h5"), "");
  EXPECT_FALSE(fs::exists(d / "missing.h5"));
  std::ofstream(d / "text.h5") << "not an HDF5 file\n";
  EXPECT_EQ(result_file_kind(d / "text.h5"), "");
  std::ofstream(d / "zero.h5").close();
  EXPECT_EQ(result_file_kind(d / "zero.h5"), "");
  fs::create_directories(d / "dir.h5");
  EXPECT_EQ(result_file_kind(d / "dir.h5"), "");
}

TEST(ResultKind, TheProbeLeavesTheFileUnchangedAndClosed) {
  TempDir d;
  write_run_file(d / "run.h5");
  const auto size = fs::file_size(d / "run.h5");
  const auto mtime = fs::last_write_time(d / "run.h5");
  const auto open_before = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
  EXPECT_EQ(result_file_kind(d / "run.h5"), "runs");
  EXPECT_EQ(H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL), open_before);
  EXPECT_EQ(fs::file_size(d / "run.h5"), size);
  EXPECT_EQ(fs::last_write_time(d / "run.h5"), mtime);
  // The file is still writable by the writer (not left open or locked).
  write_bode_file(d / "run.h5");
  EXPECT_EQ(result_file_kind(d / "run.h5"), "bode");
}

}  // namespace

}  // namespace test_result_kind
