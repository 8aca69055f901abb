// Tests of the study file (output/study_writer.hpp): round trip through read_study,
// the layout as the HDF5 C API and h5py see it, the same table whatever the chunk
// size, the partial file, bad rows and layouts, damaged files.

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "output/h5_test_util.hpp"
#include "output/hdf5_reader.hpp"
#include "output/hdf5_writer.hpp"
#include "output/study_writer.hpp"
#include "tests/temp_dir.hpp"

namespace pztsim::output {
namespace test_study_writer {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

namespace fs = std::filesystem;
using H5Handle = h5_test::Handle;

struct StudyDir : pztsim::test_util::TempDir {
  StudyDir() : pztsim::test_util::TempDir("test_study") {}
};

fs::path partial_of(const fs::path& p) { return fs::path(p) += ".partial"; }

/// The bytes of one row of layout3x2(): sample 8, 3 parameters 24, controller 15
/// ("pid_paper_long" + 1), case 11 ("step_500nm" + 1), status 1, settled 1, 5 metrics
/// 40, switches 4, 2 specs 2.
constexpr std::size_t kRowBytes = 8 + 3 * 8 + 15 + 11 + 4 + 1 + 1 + 9 * 8 + 4 + 2;

StudyLayout layout3x2() {
  StudyLayout l;
  l.parameter_columns = {"plant_a1", "plant_b0", "sensor_noise_std"};
  l.parameter_paths = {"plant.a1", "plant.b0", "sensor.noise_std"};
  l.parameter_units = {"1/s^2", "m/s^2", "m"};
  l.parameter_distributions = {"normal(mean -1.2e6, sigma 6e4)", "uniform(low 1e3, high 2e3)", "levels [1e-9, 2e-9]"};
  l.controllers = {"nsc", "pid_paper_long"};  // a 14-byte name: the field is 15 bytes
  l.cases = {"step_500nm", "step_5um"};
  l.spec_names = {"ts_ok", "os_ok"};
  l.spec_texts = {"settling_time_s <= 0.004 s", "overshoot <= 5 %"};
  return l;
}

StudyInfo info_for_test() {
  StudyInfo info;
  info.file.scenario_yaml = "name: study_test\n";
  info.file.scenario_file = "study_test.yaml";
  info.file.created_utc = "2026-01-02T03:04:05Z";
  info.file.software_version = "9.9.9";
  info.seed = 0xFEDCBA9876543210ULL;  // above 2^63: an unsigned 64-bit attribute
  info.samples = 20;
  info.method = "lhs";
  info.design = "per_sample";
  return info;
}

/// Rows of `samples` samples × 2 controllers × 2 cases, with every kind of value a
/// field can hold: NaN, ±Inf, -0, subnormals, every status, UTF-8 reasons.
std::vector<StudyRow> rows_for_test(std::uint64_t samples) {
  std::vector<StudyRow> rows;
  for (std::uint64_t s = 0; s < samples; ++s) {
    for (std::uint32_t c = 0; c < 2; ++c) {
      for (std::uint32_t k = 0; k < 2; ++k) {
        StudyRow r;
        r.sample = s;
        r.controller = c;
        r.run_case = k;
        const auto i = static_cast<double>(rows.size());
        r.parameters = {-1.2e6 * (1 + 1e-3 * i), 1500.0 + i / 7.0, 1e-9 * (1 + i)};
        r.status = static_cast<StudyStatus>((s * 4 + c * 2 + k) % 7 < 4 ? 0 : (s + c + k) % 3 + 1);
        r.settled = r.status == StudyStatus::ok && (s + k) % 3 != 0;
        r.settling_time_s = r.settled ? 1e-3 + 1e-5 * i : std::numeric_limits<double>::quiet_NaN();
        r.overshoot = (rows.size() % 5 == 0) ? -0.0 : 0.01 * i;
        r.iae = (rows.size() % 11 == 3) ? std::numeric_limits<double>::denorm_min() : 1e-10 * i;
        r.peak_abs_u = (rows.size() % 13 == 1) ? std::numeric_limits<double>::infinity() : 1e-6 * i;
        r.saturated_time_s = (rows.size() % 17 == 2) ? -std::numeric_limits<double>::infinity() : 0.1 / (1 + i);
        r.switches = static_cast<std::int32_t>(rows.size() % 4) - 1;
        r.rms_error = (rows.size() % 3 == 0) ? std::numeric_limits<double>::quiet_NaN() : 2e-8 * i;
        r.peak_error = 3e-8 * i;
        r.gain = (rows.size() % 4 == 1) ? 0.5 + 1e-3 * i : std::numeric_limits<double>::quiet_NaN();
        r.phase_deg = (rows.size() % 4 == 1) ? -10.0 - i : std::numeric_limits<double>::quiet_NaN();
        r.specs = {static_cast<std::uint8_t>(r.settled ? 1 : 0), static_cast<std::uint8_t>(s % 2)};
        if (r.status != StudyStatus::ok)
          r.reason = std::string(study_status_name(r.status)) + " at sample " + std::to_string(s) +
                     ": µ = " + std::to_string(c) + (k == 1 ? "" : " (CVODE: CV_CONV_FAILURE)");
        rows.push_back(std::move(r));
      }
    }
  }
  return rows;
}

/// Bitwise equality of doubles (NaN equals NaN, -0 differs from 0).
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_row(const StudyRow& a, const StudyRow& b, std::size_t i) {
  SCOPED_TRACE("row " + std::to_string(i));
  EXPECT_EQ(a.sample, b.sample);
  EXPECT_EQ(a.controller, b.controller);
  EXPECT_EQ(a.run_case, b.run_case);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.settled, b.settled);
  ASSERT_EQ(a.parameters.size(), b.parameters.size());
  for (std::size_t j = 0; j < a.parameters.size(); ++j)
    EXPECT_TRUE(same_bits(a.parameters[j], b.parameters[j])) << "parameter " << j;
  EXPECT_TRUE(same_bits(a.settling_time_s, b.settling_time_s)) << a.settling_time_s << " " << b.settling_time_s;
  EXPECT_TRUE(same_bits(a.overshoot, b.overshoot)) << a.overshoot << " " << b.overshoot;
  EXPECT_TRUE(same_bits(a.iae, b.iae)) << a.iae << " " << b.iae;
  EXPECT_TRUE(same_bits(a.peak_abs_u, b.peak_abs_u)) << a.peak_abs_u << " " << b.peak_abs_u;
  EXPECT_TRUE(same_bits(a.saturated_time_s, b.saturated_time_s)) << a.saturated_time_s << " " << b.saturated_time_s;
  EXPECT_TRUE(same_bits(a.rms_error, b.rms_error)) << a.rms_error << " " << b.rms_error;
  EXPECT_TRUE(same_bits(a.peak_error, b.peak_error)) << a.peak_error << " " << b.peak_error;
  EXPECT_TRUE(same_bits(a.gain, b.gain)) << a.gain << " " << b.gain;
  EXPECT_TRUE(same_bits(a.phase_deg, b.phase_deg)) << a.phase_deg << " " << b.phase_deg;
  EXPECT_EQ(a.switches, b.switches);
  EXPECT_EQ(a.specs, b.specs);
  EXPECT_EQ(a.reason, b.reason);
}

/// Writes `rows` through a writer with `chunk_rows`, appending `span` rows at a time.
void write_study(const fs::path& file, const std::vector<StudyRow>& rows, std::size_t chunk_rows, std::size_t span = 5,
                 const StudyLayout& layout = layout3x2()) {
  StudyWriter w(file, info_for_test(), layout, chunk_rows);
  for (std::size_t i = 0; i < rows.size(); i += span) {
    const std::size_t n = std::min(span, rows.size() - i);
    w.append(std::span<const StudyRow>(rows.data() + i, n));
  }
  EXPECT_EQ(w.rows(), rows.size());
  w.finish(rows.size() / 4, true);
}

/// The message of the OutputError that `f` throws ("" if it throws none).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const OutputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::vector<std::string> member_names(hid_t type) {
  std::vector<std::string> names;
  for (int i = 0; i < H5Tget_nmembers(type); ++i) {
    char* n = H5Tget_member_name(type, static_cast<unsigned>(i));
    names.emplace_back(n);
    H5free_memory(n);
  }
  return names;
}

std::vector<std::string> string_attr(hid_t obj, const char* name) {
  H5Handle a(H5Aopen(obj, name, H5P_DEFAULT), H5Aclose);
  if (!a.valid()) return {"<no attribute>"};
  H5Handle t(H5Aget_type(a.get()), H5Tclose);
  H5Handle sp(H5Aget_space(a.get()), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp.get()));
  const std::size_t size = H5Tget_size(t.get());
  std::vector<char> buf(std::max<std::size_t>(n, 1) * size, '\0');
  H5Aread(a.get(), t.get(), buf.data());
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.emplace_back(buf.data() + i * size, strnlen(buf.data() + i * size, size));
  return out;
}

/// The raw bytes of /montecarlo/samples, read with its file type (no conversion).
std::vector<unsigned char> raw_table(const fs::path& file) {
  H5Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  H5Handle d(H5Dopen2(f.get(), "/montecarlo/samples", H5P_DEFAULT), H5Dclose);
  H5Handle t(H5Dget_type(d.get()), H5Tclose);
  H5Handle sp(H5Dget_space(d.get()), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp.get()));
  std::vector<unsigned char> buf(std::max<std::size_t>(n, 1) * H5Tget_size(t.get()), 0xAB);
  EXPECT_GE(H5Dread(d.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), 0);
  buf.resize(n * H5Tget_size(t.get()));
  return buf;
}

TEST(StudyWriter, StatusNames) {
  EXPECT_STREQ(study_status_name(StudyStatus::ok), "ok");
  EXPECT_STREQ(study_status_name(StudyStatus::failed), "failed");
  EXPECT_STREQ(study_status_name(StudyStatus::invalid_parameters), "invalid_parameters");
  EXPECT_STREQ(study_status_name(StudyStatus::unstable), "unstable");
}

TEST(StudyWriter, RoundTripsRowsLayoutAndAttributes) {
  StudyDir d;
  const auto rows = rows_for_test(13);  // 52 rows: 7 chunks of 7 and 3 rows
  ASSERT_EQ(rows.size(), 52u);
  {
    StudyWriter w(d / "s.h5", info_for_test(), layout3x2(), 7);
    w.append(std::span<const StudyRow>(rows.data(), 1));
    w.append(std::span<const StudyRow>(rows.data() + 1, 20));
    w.append(std::span<const StudyRow>(rows.data() + 21, 0));
    w.append(std::span<const StudyRow>(rows.data() + 21, 31));
    EXPECT_EQ(w.rows(), 52u);
    w.finish(13, false);
  }
  const StudyTable t = read_study(d / "s.h5");
  EXPECT_EQ(t.seed, 0xFEDCBA9876543210ULL);
  EXPECT_EQ(t.samples, 20u);
  EXPECT_EQ(t.samples_done, 13u);
  EXPECT_FALSE(t.complete);
  EXPECT_EQ(t.method, "lhs");
  EXPECT_EQ(t.design, info_for_test().design);
  const StudyLayout want = layout3x2();
  EXPECT_EQ(t.layout.parameter_columns, want.parameter_columns);
  EXPECT_EQ(t.layout.parameter_paths, want.parameter_paths);
  EXPECT_EQ(t.layout.parameter_units, want.parameter_units);
  EXPECT_EQ(t.layout.parameter_distributions, want.parameter_distributions);
  EXPECT_EQ(t.layout.controllers, want.controllers);
  EXPECT_EQ(t.layout.cases, want.cases);
  EXPECT_EQ(t.layout.spec_names, want.spec_names);
  EXPECT_EQ(t.layout.spec_texts, want.spec_texts);
  ASSERT_EQ(t.rows.size(), rows.size());
  int not_ok = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    expect_same_row(t.rows[i], rows[i], i);
    not_ok += rows[i].status != StudyStatus::ok;
  }
  EXPECT_GT(not_ok, 5) << "the test rows should have failures in several chunks";

  const FileInfo fi = read_file_info(d / "s.h5");
  EXPECT_EQ(fi.software_version, "9.9.9");
  EXPECT_EQ(fi.scenario_yaml, "name: study_test\n");
  EXPECT_EQ(fi.scenario_file, "study_test.yaml");
  EXPECT_EQ(fi.created_utc, "2026-01-02T03:04:05Z");
  EXPECT_EQ(read_format_version(d / "s.h5"), kHdf5FormatVersion);
}

TEST(StudyWriter, EmptyTableAndNoParametersOrSpecs) {
  StudyDir d;
  StudyLayout l;
  l.controllers = {"lq"};
  l.cases = {"c"};
  {
    StudyWriter w(d / "e.h5", info_for_test(), l, 3);
    w.finish(0, true);
  }
  StudyTable t = read_study(d / "e.h5");
  EXPECT_TRUE(t.rows.empty());
  EXPECT_TRUE(t.complete);
  EXPECT_TRUE(t.layout.parameter_columns.empty());
  EXPECT_TRUE(t.layout.spec_names.empty());
  EXPECT_EQ(t.layout.controllers, l.controllers);

  StudyRow r;
  r.sample = 4;
  r.switches = 7;
  {
    StudyWriter w(d / "one.h5", info_for_test(), l, 3);
    w.append(std::span<const StudyRow>(&r, 1));
    w.finish(1, true);
  }
  t = read_study(d / "one.h5");
  ASSERT_EQ(t.rows.size(), 1u);
  expect_same_row(t.rows[0], r, 0);
}

TEST(StudyWriter, LayoutAsTheCApiSeesIt) {
  StudyDir d;
  const auto rows = rows_for_test(13);
  write_study(d / "s.h5", rows, 7);
  H5Handle f(H5Fopen((d / "s.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(f.valid());

  {  // root attributes
    EXPECT_EQ(string_attr(f.get(), "kind"), std::vector<std::string>{"montecarlo"});
    EXPECT_EQ(string_attr(f.get(), "method"), std::vector<std::string>{"lhs"});
    for (const char* name : {"seed", "samples", "samples_done"}) {
      H5Handle a(H5Aopen(f.get(), name, H5P_DEFAULT), H5Aclose);
      ASSERT_TRUE(a.valid()) << name;
      H5Handle t(H5Aget_type(a.get()), H5Tclose);
      EXPECT_TRUE(H5Tequal(t.get(), H5T_STD_U64LE) > 0) << name << " is not uint64";
    }
    std::uint64_t seed = 0, done = 0;
    int complete = -1;
    H5Handle a(H5Aopen(f.get(), "seed", H5P_DEFAULT), H5Aclose);
    H5Aread(a.get(), H5T_NATIVE_UINT64, &seed);
    H5Handle b(H5Aopen(f.get(), "samples_done", H5P_DEFAULT), H5Aclose);
    H5Aread(b.get(), H5T_NATIVE_UINT64, &done);
    H5Handle c(H5Aopen(f.get(), "complete", H5P_DEFAULT), H5Aclose);
    H5Handle ct(H5Aget_type(c.get()), H5Tclose);
    EXPECT_TRUE(H5Tequal(ct.get(), H5T_STD_I32LE) > 0);
    H5Aread(c.get(), H5T_NATIVE_INT, &complete);
    EXPECT_EQ(seed, 0xFEDCBA9876543210ULL);
    EXPECT_EQ(done, 13u);
    EXPECT_EQ(complete, 1);
  }

  H5Handle ds(H5Dopen2(f.get(), "/montecarlo/samples", H5P_DEFAULT), H5Dclose);
  ASSERT_TRUE(ds.valid());
  {  // extendible, chunked in 7 rows
    H5Handle sp(H5Dget_space(ds.get()), H5Sclose);
    hsize_t dims[1], maxdims[1];
    ASSERT_EQ(H5Sget_simple_extent_ndims(sp.get()), 1);
    H5Sget_simple_extent_dims(sp.get(), dims, maxdims);
    EXPECT_EQ(dims[0], 52u);
    EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
    H5Handle dcpl(H5Dget_create_plist(ds.get()), H5Pclose);
    EXPECT_EQ(H5Pget_layout(dcpl.get()), H5D_CHUNKED);
    hsize_t chunk[1] = {0};
    EXPECT_EQ(H5Pget_chunk(dcpl.get(), 1, chunk), 1);
    EXPECT_EQ(chunk[0], 7u);
  }
  H5Handle type(H5Dget_type(ds.get()), H5Tclose);
  ASSERT_EQ(H5Tget_class(type.get()), H5T_COMPOUND);
  const std::vector<std::string> want_names = {
      "sample",     "plant_a1", "plant_b0",   "sensor_noise_std", "controller",
      "case",       "segment",  "status",     "settled",          "settling_time_s",
      "overshoot",  "iae",      "peak_abs_u", "saturated_time_s", "rms_error",
      "peak_error", "gain",     "phase_deg",  "switches",         "ts_ok",
      "os_ok"};
  EXPECT_EQ(member_names(type.get()), want_names);
  // Packed: each member starts where the one before ends, and they fill the row.
  std::size_t offset = 0;
  for (unsigned i = 0; i < want_names.size(); ++i) {
    EXPECT_EQ(H5Tget_member_offset(type.get(), i), offset) << want_names[i];
    H5Handle m(H5Tget_member_type(type.get(), i), H5Tclose);
    offset += H5Tget_size(m.get());
  }
  EXPECT_EQ(H5Tget_size(type.get()), offset);
  EXPECT_EQ(offset, kRowBytes);
  const auto member_type = [&](const char* name) {
    return H5Handle(H5Tget_member_type(type.get(), static_cast<unsigned>(H5Tget_member_index(type.get(), name))),
                    H5Tclose);
  };
  EXPECT_TRUE(H5Tequal(member_type("sample").get(), H5T_STD_U64LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("plant_b0").get(), H5T_IEEE_F64LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("iae").get(), H5T_IEEE_F64LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("settled").get(), H5T_STD_U8LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("switches").get(), H5T_STD_I32LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("segment").get(), H5T_STD_U32LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("rms_error").get(), H5T_IEEE_F64LE) > 0);
  EXPECT_TRUE(H5Tequal(member_type("os_ok").get(), H5T_STD_U8LE) > 0);
  for (const auto& [name, size] : {std::pair<const char*, std::size_t>{"controller", 15}, {"case", 11}}) {
    H5Handle s = member_type(name);
    EXPECT_EQ(H5Tget_class(s.get()), H5T_STRING) << name;
    EXPECT_EQ(H5Tis_variable_str(s.get()), 0) << name;
    EXPECT_EQ(H5Tget_size(s.get()), size) << name;
    EXPECT_EQ(H5Tget_strpad(s.get()), H5T_STR_NULLTERM) << name;
    EXPECT_EQ(H5Tget_cset(s.get()), H5T_CSET_UTF8) << name;
  }
  {
    H5Handle e = member_type("status");
    ASSERT_EQ(H5Tget_class(e.get()), H5T_ENUM);
    H5Handle base(H5Tget_super(e.get()), H5Tclose);
    EXPECT_TRUE(H5Tequal(base.get(), H5T_STD_U8LE) > 0);
    ASSERT_EQ(H5Tget_nmembers(e.get()), 4);
    const char* names[] = {"ok", "failed", "invalid_parameters", "unstable"};
    for (unsigned i = 0; i < 4; ++i) {
      std::uint8_t v = 0xFF;
      H5Tget_member_value(e.get(), i, &v);
      ASSERT_LT(v, 4);
      char* n = H5Tget_member_name(e.get(), i);
      EXPECT_STREQ(n, names[v]) << "value " << static_cast<int>(v);
      H5free_memory(n);
    }
  }
  EXPECT_EQ(string_attr(ds.get(), "units"),
            (std::vector<std::string>{"1",   "1/s^2", "m/s^2", "m", "",  "",  "1",   "",      "1", "s", "1",
                                      "m*s", "m",     "s",     "m", "m", "1", "deg", "count", "1", "1"}));
  EXPECT_EQ(string_attr(ds.get(), "parameter_paths"), layout3x2().parameter_paths);
  EXPECT_EQ(string_attr(ds.get(), "spec_texts"), layout3x2().spec_texts);
  EXPECT_EQ(string_attr(ds.get(), "controllers"), layout3x2().controllers);
  EXPECT_EQ(string_attr(ds.get(), "cases"), layout3x2().cases);

  {  // failures: {row uint64, reason vlen UTF-8}, extendible
    H5Handle fd(H5Dopen2(f.get(), "/montecarlo/failures", H5P_DEFAULT), H5Dclose);
    ASSERT_TRUE(fd.valid());
    H5Handle ft(H5Dget_type(fd.get()), H5Tclose);
    EXPECT_EQ(member_names(ft.get()), (std::vector<std::string>{"row", "reason"}));
    H5Handle r0(H5Tget_member_type(ft.get(), 0), H5Tclose);
    H5Handle r1(H5Tget_member_type(ft.get(), 1), H5Tclose);
    EXPECT_TRUE(H5Tequal(r0.get(), H5T_STD_U64LE) > 0);
    EXPECT_GT(H5Tis_variable_str(r1.get()), 0);
    EXPECT_EQ(H5Tget_cset(r1.get()), H5T_CSET_UTF8);
    H5Handle sp(H5Dget_space(fd.get()), H5Sclose);
    hsize_t dims[1], maxdims[1];
    H5Sget_simple_extent_dims(sp.get(), dims, maxdims);
    std::size_t not_ok = 0;
    for (const auto& r : rows) not_ok += r.status != StudyStatus::ok;
    EXPECT_EQ(dims[0], not_ok);
    EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
  }
  {  // parameters: {path, distribution, unit}, one row per parameter
    H5Handle pd(H5Dopen2(f.get(), "/montecarlo/parameters", H5P_DEFAULT), H5Dclose);
    ASSERT_TRUE(pd.valid());
    H5Handle pt(H5Dget_type(pd.get()), H5Tclose);
    EXPECT_EQ(member_names(pt.get()), (std::vector<std::string>{"path", "distribution", "unit"}));
    for (unsigned i = 0; i < 3; ++i) {
      H5Handle m(H5Tget_member_type(pt.get(), i), H5Tclose);
      EXPECT_GT(H5Tis_variable_str(m.get()), 0) << i;
    }
    H5Handle sp(H5Dget_space(pd.get()), H5Sclose);
    EXPECT_EQ(H5Sget_simple_extent_npoints(sp.get()), 3);
  }
}

// The table as read is the same whatever the chunk size and however the rows were
// handed over: the rows, and the bytes of the dataset read with its own file type.
TEST(StudyWriter, SameTableWhateverTheChunkSize) {
  StudyDir d;
  const auto rows = rows_for_test(13);
  write_study(d / "c7.h5", rows, 7, 5);
  write_study(d / "c50.h5", rows, 50, 52);
  write_study(d / "c1.h5", rows, 1, 1);
  write_study(d / "c4096.h5", rows, 4096, 3);
  const auto ref = read_study(d / "c7.h5");
  const auto bytes = raw_table(d / "c7.h5");
  ASSERT_EQ(bytes.size(), 52 * kRowBytes);
  for (const char* name : {"c50.h5", "c1.h5", "c4096.h5"}) {
    SCOPED_TRACE(name);
    const auto t = read_study(d / name);
    ASSERT_EQ(t.rows.size(), ref.rows.size());
    for (std::size_t i = 0; i < t.rows.size(); ++i) expect_same_row(t.rows[i], ref.rows[i], i);
    EXPECT_TRUE(raw_table(d / name) == bytes) << "the raw bytes of /montecarlo/samples differ";
  }
  // The padding of the string fields is zero: a row's bytes are a function of the row.
  const std::size_t ctrl_offset = 8 + 3 * 8;
  const StudyLayout layout = layout3x2();
  for (std::size_t i = 0; i < 52; ++i) {
    const std::string& name = layout.controllers[rows[i].controller];
    for (std::size_t b = name.size(); b < 15; ++b)
      ASSERT_EQ(bytes[i * kRowBytes + ctrl_offset + b], 0) << i << " " << b;
  }
}

TEST(StudyWriter, PartialFileOnlyWhileUnfinished) {
  StudyDir d;
  const fs::path file = d / "p.h5";
  const auto rows = rows_for_test(3);
  {  // unfinished: FILE.partial while it writes, nothing afterwards
    StudyWriter w(file, info_for_test(), layout3x2(), 4);
    EXPECT_TRUE(fs::exists(partial_of(file)));
    EXPECT_FALSE(fs::exists(file));
    w.append(rows);
    EXPECT_TRUE(fs::exists(partial_of(file)));
  }
  EXPECT_FALSE(fs::exists(partial_of(file)));
  EXPECT_FALSE(fs::exists(file));

  {  // finished: FILE only
    StudyWriter w(file, info_for_test(), layout3x2(), 4);
    w.append(rows);
    w.finish(3, true);
    EXPECT_TRUE(fs::exists(file));
    EXPECT_FALSE(fs::exists(partial_of(file)));
    EXPECT_TRUE(contains(error_of([&] { w.append(rows); }), "append() after finish()"));
    EXPECT_TRUE(contains(error_of([&] { w.finish(3, true); }), "finish() after finish()"));
  }
  EXPECT_TRUE(fs::exists(file));
  EXPECT_FALSE(fs::exists(partial_of(file)));
  EXPECT_EQ(read_study(file).rows.size(), rows.size());

  {  // an unfinished writer leaves a previous FILE as it was
    StudyWriter w(file, info_for_test(), layout3x2(), 4);
    w.append(std::span<const StudyRow>(rows.data(), 2));
  }
  EXPECT_FALSE(fs::exists(partial_of(file)));
  EXPECT_EQ(read_study(file).rows.size(), rows.size());

  // A directory that does not exist: OutputError naming the file, nothing left.
  const std::string msg = error_of([&] { StudyWriter w(d / "no_such_dir" / "x.h5", info_for_test(), layout3x2()); });
  EXPECT_TRUE(contains(msg, "study file '")) << msg;
  EXPECT_TRUE(contains(msg, "H5Fcreate failed")) << msg;
  EXPECT_TRUE(contains(msg, "x.h5.partial")) << msg;
}

// A write that fails (here a file size limit, as a full disk would) throws naming the
// file, the object and the system's reason; the writer then refuses more rows, and
// FILE.partial goes when it is destroyed. Run in a child process, which the limit is
// set in.
TEST(StudyWriter, AFailedWriteThrowsAndLeavesNoFile) {
  StudyDir d;
  const fs::path file = d / "full.h5";
  const fs::path report = d / "report.txt";
  auto rows = rows_for_test(64);  // 256 rows a span, of samples 64 k ... 64 k + 63 in span k
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    signal(SIGXFSZ, SIG_IGN);  // write() past the limit fails with EFBIG
    int code = 10;
    std::string first, second;
    {
      StudyWriter w(file, info_for_test(), layout3x2(), 64);
      const rlimit lim{512 * 1024, 512 * 1024};
      if (setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(11);
      try {
        for (int k = 0; k < 100; ++k) {  // 2.7 MB of rows, past the limit
          w.append(rows);
          for (auto& r : rows) r.sample += 64;
        }
        code = 12;  // nothing threw
      } catch (const OutputError& e) {
        first = e.what();
        second = error_of([&] { w.append(rows); });
        code = 0;
      }
    }
    const bool left = fs::exists(partial_of(file)) || fs::exists(file);
    std::ofstream(report) << first << "\n" << second << "\n";
    _exit(left ? 13 : code);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  std::ifstream in(report);
  std::string first, second;
  std::getline(in, first);
  std::getline(in, second);
  ASSERT_EQ(WEXITSTATUS(status), 0) << "13: a file was left; 12: nothing threw\n" << first;
  EXPECT_TRUE(contains(first, "study file '" + file.string() + "': ")) << first;
  EXPECT_TRUE(contains(first, "H5Dwrite failed for /montecarlo/samples in '" + partial_of(file).string() + "'"))
      << first;
  EXPECT_TRUE(contains(first, "File too large")) << first;
  EXPECT_TRUE(contains(second, "append() after a failed write")) << second;
  EXPECT_FALSE(fs::exists(partial_of(file)));
  EXPECT_FALSE(fs::exists(file));
}

TEST(StudyWriter, BadRowsThrowNamingWhatIsWrong) {
  StudyDir d;
  const fs::path file = d / "b.h5";
  const auto good = rows_for_test(2);
  StudyWriter w(file, info_for_test(), layout3x2(), 3);
  w.append(std::span<const StudyRow>(good.data(), 2));
  struct Case {
    std::function<void(StudyRow&)> spoil;
    std::vector<std::string> parts;
  };
  const Case cases[] = {
      {[](StudyRow& r) { r.parameters.pop_back(); },
       {"row 2 (sample 0)", "2 parameter values", "3 parameter columns (plant_a1, plant_b0, sensor_noise_std)"}},
      {[](StudyRow& r) { r.specs.push_back(1); }, {"row 2", "3 spec results", "2 specs (ts_ok, os_ok)"}},
      {[](StudyRow& r) { r.specs[1] = 2; }, {"spec os_ok is 2, expected 0 or 1"}},
      {[](StudyRow& r) { r.controller = 2; }, {"controller index 2 is out of range", "2 controllers"}},
      {[](StudyRow& r) { r.run_case = 7; }, {"case index 7 is out of range", "2 cases"}},
      {[](StudyRow& r) { r.status = static_cast<StudyStatus>(9); }, {"status 9 is not a StudyStatus"}},
      {[](StudyRow& r) {
         r.status = StudyStatus::ok;
         r.reason = "why";
       },
       {"its status is ok but it has a reason ('why')"}},
      {[](StudyRow& r) {
         r.controller = 0;
         r.run_case = 1;
       },
       {"(sample, controller, case) = (0, 0, 1) does not come after (0, 0, 1)", "sample order"}},
  };
  for (const Case& c : cases) {
    StudyRow r = good[2];  // sample 0, controller 1, case 0: row 2 of the table
    c.spoil(r);
    const std::vector<StudyRow> span = {r, good[3]};
    const std::string msg = error_of([&] { w.append(span); });
    ASSERT_FALSE(msg.empty()) << c.parts.front();
    EXPECT_TRUE(contains(msg, "study file '" + file.string() + "': ")) << msg;
    for (const auto& p : c.parts) EXPECT_TRUE(contains(msg, p)) << msg << "\n  lacks: " << p;
    EXPECT_EQ(w.rows(), 2u) << msg;
  }
  // A bad row second in its span: the good one before it is not taken either.
  {
    std::vector<StudyRow> span = {good[3], good[2]};
    const std::string msg = error_of([&] { w.append(span); });
    EXPECT_TRUE(contains(msg, "row 3 (sample 0): (sample, controller, case) = (0, 1, 0) does not come after (0, 1, 1)"))
        << msg;
    EXPECT_EQ(w.rows(), 2u);
  }
  // The writer goes on: the rows before the bad ones and those after are in the file.
  w.append(std::span<const StudyRow>(good.data() + 2, good.size() - 2));
  w.finish(2, true);
  const auto t = read_study(file);
  ASSERT_EQ(t.rows.size(), good.size());
  for (std::size_t i = 0; i < good.size(); ++i) expect_same_row(t.rows[i], good[i], i);
}

TEST(StudyWriter, NameCollisionsAndBadLayoutsThrowAtConstruction) {
  StudyDir d;
  const fs::path file = d / "n.h5";
  struct Case {
    std::function<void(StudyLayout&)> spoil;
    std::string part;
  };
  const Case cases[] = {
      {[](StudyLayout& l) { l.parameter_columns[1] = "status"; },
       "parameter column 1 'status' is the name of a fixed field of the table"},
      {[](StudyLayout& l) { l.parameter_columns[0] = "sample"; },
       "parameter column 0 'sample' is the name of a fixed field"},
      {[](StudyLayout& l) { l.spec_names[0] = "iae"; }, "spec 0 'iae' is the name of a fixed field"},
      {[](StudyLayout& l) { l.spec_names[1] = "case"; }, "spec 1 'case' is the name of a fixed field"},
      {[](StudyLayout& l) { l.spec_names[1] = "plant_b0"; }, "spec 1 'plant_b0' is the name of parameter column 1"},
      {[](StudyLayout& l) { l.parameter_columns[2] = "plant_a1"; },
       "parameter column 2 'plant_a1' is the name of parameter column 0"},
      {[](StudyLayout& l) { l.spec_names[1] = "ts_ok"; }, "spec 1 'ts_ok' is the name of spec 0"},
      {[](StudyLayout& l) { l.parameter_columns[0] = ""; }, "parameter column 0 is empty"},
      {[](StudyLayout& l) { l.parameter_columns[0] = "plant/a1"; }, "parameter column 0 'plant/a1' contains '/'"},
      {[](StudyLayout& l) {
         l.controllers = {"nsc", "nsc"};
       },
       "controller 1 'nsc' is a duplicate name"},
      {[](StudyLayout& l) { l.cases.push_back("step_500nm"); }, "case 2 'step_500nm' segment 0 is a duplicate cell"},
      {[](StudyLayout& l) { l.segments = {0}; }, "1 segments for 2 cases"},
      {[](StudyLayout& l) {
         l.segments = {0, 1};
         l.segment_kinds = {"step", "ramp"};
       },
       "segment kind 'ramp' is not step, stair, trace, retrace or sine"},
      {[](StudyLayout& l) {
         l.segment_durations_s = {0, -1e-3};
       },
       "a segment duration is negative"},
      {[](StudyLayout& l) { l.parameter_units.pop_back(); }, "2 parameter_units for 3 parameter_columns"},
      {[](StudyLayout& l) { l.parameter_paths.push_back("x"); }, "4 parameter_paths for 3 parameter_columns"},
      {[](StudyLayout& l) { l.parameter_distributions.clear(); }, "0 parameter_distributions for 3"},
      {[](StudyLayout& l) { l.spec_texts.pop_back(); }, "1 spec_texts for 2 spec_names"},
  };
  for (const Case& c : cases) {
    StudyLayout l = layout3x2();
    c.spoil(l);
    const std::string msg = error_of([&] { StudyWriter w(file, info_for_test(), l); });
    EXPECT_TRUE(contains(msg, "study file '" + file.string() + "': ")) << msg;
    EXPECT_TRUE(contains(msg, c.part)) << msg << "\n  lacks: " << c.part;
    EXPECT_FALSE(fs::exists(partial_of(file)));
    EXPECT_FALSE(fs::exists(file));
  }
  const std::string msg = error_of([&] { StudyWriter w(file, info_for_test(), layout3x2(), 0); });
  EXPECT_TRUE(contains(msg, "chunk_rows is 0")) << msg;
}

// --- damaged and foreign files -------------------------------------------------------

/// Opens a finished study file for writing with the C API and lets `edit` change it.
void edit_file(const fs::path& file, const std::function<void(hid_t)>& edit) {
  H5Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  ASSERT_TRUE(f.valid());
  edit(f.get());
}

void replace_int_attr(hid_t obj, const char* name, hid_t type, long long v) {
  H5Adelete(obj, name);
  H5Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  H5Handle a(H5Acreate2(obj, name, type, sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  H5Awrite(a.get(), H5T_NATIVE_LLONG, &v);
}

/// A dataset `name` under `parent` of a compound type with the given (name, type) members.
void write_compound(hid_t parent, const char* name, const std::vector<std::pair<std::string, hid_t>>& members,
                    std::size_t rows) {
  std::size_t size = 0;
  for (const auto& m : members) size += H5Tget_size(m.second);
  H5Handle t(H5Tcreate(H5T_COMPOUND, size), H5Tclose);
  std::size_t off = 0;
  for (const auto& m : members) {
    H5Tinsert(t.get(), m.first.c_str(), off, m.second);
    off += H5Tget_size(m.second);
  }
  const hsize_t dims[1] = {rows};
  H5Handle sp(H5Screate_simple(1, dims, nullptr), H5Sclose);
  H5Handle ds(H5Dcreate2(parent, name, t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  std::vector<unsigned char> zero(std::max<std::size_t>(rows, 1) * size, 0);
  if (rows > 0) H5Dwrite(ds.get(), t.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, zero.data());
}

TEST(StudyWriter, DamagedOrForeignFilesGiveOutputErrorNamingFileAndObject) {
  StudyDir d;
  const auto rows = rows_for_test(13);
  const fs::path good = d / "good.h5";
  write_study(good, rows, 7);
  const std::string size_before = std::to_string(fs::file_size(good));

  struct Case {
    const char* name;
    std::function<void(const fs::path&)> damage;
    std::vector<std::string> parts;  // besides the file name
  };
  const auto edit = [](std::function<void(hid_t)> e) { return [e](const fs::path& p) { edit_file(p, e); }; };
  const Case cases[] = {
      {"truncated to half", [](const fs::path& p) { fs::resize_file(p, fs::file_size(p) / 2); }, {}},
      {"truncated to 600 bytes", [](const fs::path& p) { fs::resize_file(p, 600); }, {}},
      {"not HDF5",
       [](const fs::path& p) { std::ofstream(p, std::ios::trunc) << "sample,controller\n0,nsc\n"; },
       {"H5Fopen failed"}},
      {"a run file (write_hdf5)",
       [](const fs::path& p) {
         FileInfo info;
         write_hdf5(p, info, {});
       },
       {"/ attribute kind", "is missing: not a study file"}},
      {"kind is bode",
       edit([](hid_t f) {
         H5Adelete(f, "kind");
         H5Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
         H5Tset_size(t.get(), 5);
         H5Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
         H5Handle a(H5Acreate2(f, "kind", t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
         H5Awrite(a.get(), t.get(), "bode");
       }),
       {"/ attribute kind", "is 'bode', expected 'montecarlo'"}},
      {"seed is float64",
       edit([](hid_t f) { replace_int_attr(f, "seed", H5T_IEEE_F64LE, 3); }),
       {"/ attribute seed", "is float64, expected uint64"}},
      {"samples_done is signed",
       edit([](hid_t f) { replace_int_attr(f, "samples_done", H5T_STD_I64LE, 3); }),
       {"/ attribute samples_done", "is int64, expected uint64"}},
      {"complete is 2",
       edit([](hid_t f) { replace_int_attr(f, "complete", H5T_STD_I32LE, 2); }),
       {"/ attribute complete", "is 2, expected 0 or 1"}},
      {"no samples",
       edit([](hid_t f) { H5Ldelete(f, "/montecarlo/samples", H5P_DEFAULT); }),
       {"H5Dopen2 failed for /montecarlo/samples"}},
      {"no failures",
       edit([](hid_t f) { H5Ldelete(f, "/montecarlo/failures", H5P_DEFAULT); }),
       {"H5Dopen2 failed for /montecarlo/failures"}},
      {"samples of float64",
       edit([](hid_t f) {
         H5Ldelete(f, "/montecarlo/samples", H5P_DEFAULT);
         const hsize_t dims[1] = {4};
         H5Handle sp(H5Screate_simple(1, dims, nullptr), H5Sclose);
         H5Handle ds(
             H5Dcreate2(f, "/montecarlo/samples", H5T_IEEE_F64LE, sp.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
             H5Dclose);
       }),
       {"/montecarlo/samples in '", "is float64, expected a compound"}},
      {"status of uint8, not an enum",
       edit([](hid_t f) {
         H5Ldelete(f, "/montecarlo/samples", H5P_DEFAULT);
         H5Handle s(H5Tcopy(H5T_C_S1), H5Tclose);
         H5Tset_size(s.get(), 4);
         write_compound(
             f, "/montecarlo/samples",
             {{"sample", H5T_STD_U64LE}, {"controller", s.get()}, {"case", s.get()}, {"status", H5T_STD_U8LE}}, 2);
       }),
       {"/montecarlo/samples in '", "member 3 'status' is uint8, expected an enum over uint8"}},
      {"a member missing",
       edit([](hid_t f) {
         H5Ldelete(f, "/montecarlo/samples", H5P_DEFAULT);
         write_compound(f, "/montecarlo/samples", {{"sample", H5T_STD_U64LE}, {"x", H5T_IEEE_F64LE}}, 2);
       }),
       {"/montecarlo/samples in '", "has 2 members, the field controller is missing"}},
      {"sample of int32",
       edit([](hid_t f) {
         H5Ldelete(f, "/montecarlo/samples", H5P_DEFAULT);
         write_compound(f, "/montecarlo/samples", {{"sample", H5T_STD_I32LE}}, 1);
       }),
       {"member 0 'sample' is int32, expected uint64"}},
      {"units of one entry too few",
       edit([](hid_t f) {
         H5Handle ds(H5Dopen2(f, "/montecarlo/samples", H5P_DEFAULT), H5Dclose);
         H5Adelete(ds.get(), "units");
         H5Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
         H5Tset_size(t.get(), 2);
         const hsize_t dims[1] = {20};
         H5Handle sp(H5Screate_simple(1, dims, nullptr), H5Sclose);
         H5Handle a(H5Acreate2(ds.get(), "units", t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
         std::vector<char> buf(40, '\0');
         H5Awrite(a.get(), t.get(), buf.data());
       }),
       {"/montecarlo/samples attribute units", "holds 20 strings, expected 21 (one per field)"}},
      {"segments of one cell too few",
       edit([](hid_t f) {
         H5Handle ds(H5Dopen2(f, "/montecarlo/samples", H5P_DEFAULT), H5Dclose);
         H5Adelete(ds.get(), "segments");
         const hsize_t dims[1] = {1};
         H5Handle sp(H5Screate_simple(1, dims, nullptr), H5Sclose);
         H5Handle a(H5Acreate2(ds.get(), "segments", H5T_STD_U64LE, sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
         const std::uint64_t v = 0;
         H5Awrite(a.get(), H5T_NATIVE_UINT64, &v);
       }),
       {"/montecarlo/samples attribute segments", "holds 1 values, expected 2 (one per entry of cases)"}},
      {"controllers without pid_paper_long",
       edit([](hid_t f) {
         H5Handle ds(H5Dopen2(f, "/montecarlo/samples", H5P_DEFAULT), H5Dclose);
         H5Adelete(ds.get(), "controllers");
         H5Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
         H5Tset_size(t.get(), 4);
         const hsize_t dims[1] = {1};
         H5Handle sp(H5Screate_simple(1, dims, nullptr), H5Sclose);
         H5Handle a(H5Acreate2(ds.get(), "controllers", t.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
         H5Awrite(a.get(), t.get(), "nsc");
       }),
       {"/montecarlo/samples in '", "row 2: controller 'pid_paper_long' is not in its attribute controllers"}},
      {"failures without an entry",
       edit([](hid_t f) {
         H5Handle ds(H5Dopen2(f, "/montecarlo/failures", H5P_DEFAULT), H5Dclose);
         const hsize_t one[1] = {1};
         H5Dset_extent(ds.get(), one);
       }),
       {"/montecarlo/failures in '", "has no entry for row", "whose status is"}},
      {"failures of fixed-length strings",
       edit([](hid_t f) {
         H5Ldelete(f, "/montecarlo/failures", H5P_DEFAULT);
         H5Handle s(H5Tcopy(H5T_C_S1), H5Tclose);
         H5Tset_size(s.get(), 8);
         write_compound(f, "/montecarlo/failures", {{"row", H5T_STD_U64LE}, {"reason", s.get()}}, 1);
       }),
       {"/montecarlo/failures in '",
        "member 'reason' is a fixed-length string of 8 bytes, expected a variable-length string"}},
      {"parameters of one row",
       edit([](hid_t f) {
         hid_t type = -1;
         {
           H5Handle p(H5Dopen2(f, "/montecarlo/parameters", H5P_DEFAULT), H5Dclose);
           type = H5Dget_type(p.get());
         }
         H5Handle tt(type, H5Tclose);
         H5Ldelete(f, "/montecarlo/parameters", H5P_DEFAULT);
         const hsize_t dims[1] = {1};
         H5Handle sp(H5Screate_simple(1, dims, nullptr), H5Sclose);
         H5Handle ds(H5Dcreate2(f, "/montecarlo/parameters", tt.get(), sp.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                     H5Dclose);
       }),
       {"/montecarlo/parameters in '", "has 1 rows", "has 3 parameter columns"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path p = d / (std::string("damaged_") + std::to_string(&c - cases) + ".h5");
    fs::copy_file(good, p, fs::copy_options::overwrite_existing);
    c.damage(p);
    const std::string msg = error_of([&] { (void)read_study(p); });
    ASSERT_FALSE(msg.empty()) << "read_study accepted it";
    EXPECT_TRUE(contains(msg, p.string())) << msg;
    for (const auto& part : c.parts) EXPECT_TRUE(contains(msg, part)) << msg << "\n  lacks: " << part;
  }
  EXPECT_EQ(std::to_string(fs::file_size(good)), size_before);
  EXPECT_EQ(read_study(good).rows.size(), rows.size());
}

// --- h5py: the file as a user reads it ------------------------------------------------

struct Shell {
  int code;
  std::string out;
};

Shell run_shell(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, ""};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p)) out += buf.data();
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, '\t')) cells.push_back(cell);
  if (!line.empty() && line.back() == '\t') cells.emplace_back();
  return cells;
}

double from_hex(const std::string& s) { return std::strtod(s.c_str(), nullptr); }

TEST(StudyWriter, H5pyReadsTheLayoutAndTheRowsAsWritten) {
  StudyDir d;
  const auto rows = rows_for_test(13);
  // Two stairs of one staircase case, as the cells of a study of it (segments 1 and 2).
  StudyLayout stairs = layout3x2();
  stairs.cases = {"stairs", "stairs"};
  stairs.segments = {1, 2};
  stairs.segment_kinds = {"stair", "stair"};
  stairs.segment_durations_s = {6e-3, 4e-3};
  write_study(d / "s.h5", rows, 7, 5, stairs);
  {
    const StudyTable t = read_study(d / "s.h5");
    EXPECT_EQ(t.layout.segments, stairs.segments);
    EXPECT_EQ(t.layout.segment_kinds, stairs.segment_kinds);
    EXPECT_EQ(t.layout.segment_durations_s, stairs.segment_durations_s);
    ASSERT_EQ(t.rows.size(), rows.size());
    for (std::size_t i = 0; i < rows.size(); ++i) expect_same_row(t.rows[i], rows[i], i);
  }
  const std::string script = std::string(PZTSIM_SOURCE_DIR) + "/tests/reference/check_study_h5py.py";
  const fs::path err = d / "stderr.txt";
  const Shell r =
      run_shell("/usr/bin/python3 " + script + " '" + (d / "s.h5").string() + "' 7 2>'" + err.string() + "'");
  std::ifstream in(err);
  const std::string stderr_text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(r.code, 0) << stderr_text << "(python3-h5py is installed by tools/install-deps.sh)";
  std::istringstream lines(r.out);
  std::size_t i = 0;
  const StudyLayout& l = stairs;
  for (std::string line; std::getline(lines, line); ++i) {
    ASSERT_LT(i, rows.size()) << line;
    const StudyRow& w = rows[i];
    const auto c = split_tabs(line);
    ASSERT_EQ(c.size(), 1u + 3 + 5 + 9 + 1 + 2 + 1) << line;
    SCOPED_TRACE("row " + std::to_string(i) + ": " + line);
    EXPECT_EQ(c[0], std::to_string(w.sample));
    for (std::size_t j = 0; j < 3; ++j) EXPECT_TRUE(same_bits(from_hex(c[1 + j]), w.parameters[j])) << j;
    EXPECT_EQ(c[4], l.controllers[w.controller]);
    EXPECT_EQ(c[5], l.cases[w.run_case]);
    EXPECT_EQ(c[6], std::to_string(l.segment(w.run_case)));
    EXPECT_EQ(c[7], study_status_name(w.status));
    EXPECT_EQ(c[8], w.settled ? "1" : "0");
    const double metrics[] = {w.settling_time_s, w.overshoot,  w.iae,  w.peak_abs_u, w.saturated_time_s,
                              w.rms_error,       w.peak_error, w.gain, w.phase_deg};
    for (std::size_t m = 0; m < 9; ++m) {
      const double v = from_hex(c[9 + m]);
      if (std::isnan(metrics[m]))
        EXPECT_TRUE(std::isnan(v)) << m;
      else
        EXPECT_TRUE(same_bits(v, metrics[m])) << m << ": " << c[9 + m];
    }
    EXPECT_EQ(c[18], std::to_string(w.switches));
    EXPECT_EQ(c[19], std::to_string(w.specs[0]));
    EXPECT_EQ(c[20], std::to_string(w.specs[1]));
    EXPECT_EQ(c[21], w.reason);
  }
  EXPECT_EQ(i, rows.size());
}

}  // namespace
}  // namespace test_study_writer
}  // namespace pztsim::output
