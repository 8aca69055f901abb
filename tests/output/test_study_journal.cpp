// Tests of the study journal (output/study_journal.hpp): rows come back bit for bit;
// a journal cut at any byte gives back exactly the whole records before the cut, and
// continuing it gives the same bytes as a journal never cut; a damaged record ends
// the recovered prefix; another study's journal and a file that is no journal are
// refused with a message that says why.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "output/run_record.hpp"
#include "output/study_journal.hpp"
#include "tests/temp_dir.hpp"

namespace pztsim::output {
namespace test_study_journal {  // this file's own scope in a unity batch (tests/CMakeLists.txt)
namespace {

namespace fs = std::filesystem;
using pztsim::test_util::TempDir;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << bytes;
}

std::uint64_t bits(double x) {
  std::uint64_t b = 0;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// The rows of sample i: 2 controllers x 2 cases, with values that a text format
/// would not keep (a NaN with a payload, -0, denormals, the largest double), failure
/// reasons of varying length, and spec results.
std::vector<StudyRow> rows_of(std::uint64_t i) {
  std::vector<StudyRow> rows;
  for (std::uint32_t c = 0; c < 2; ++c)
    for (std::uint32_t k = 0; k < 2; ++k) {
      StudyRow r;
      r.sample = i;
      r.controller = c;
      r.run_case = k;
      r.status = (i + c + k) % 4 == 3 ? StudyStatus::unstable
                 : (i + k) % 5 == 4   ? StudyStatus::failed
                                      : StudyStatus::ok;
      r.settled = r.status == StudyStatus::ok && k == 0;
      std::uint64_t payload = 0x7ff8000000000000ull | (i * 7 + c);
      double nan_payload = 0;
      std::memcpy(&nan_payload, &payload, sizeof payload);
      r.settling_time_s = r.settled ? 1e-3 * (1.0 + static_cast<double>(i) / 3.0) : nan_payload;
      r.overshoot = (i % 2 == 0) ? -0.0 : std::numeric_limits<double>::denorm_min() * static_cast<double>(i);
      r.iae = std::numeric_limits<double>::max() / static_cast<double>(i + 1);
      r.peak_abs_u = 10.0 / 3.0 + static_cast<double>(c);
      r.saturated_time_s = std::ldexp(1.0, -static_cast<int>(i % 60));
      r.switches = static_cast<std::int32_t>(i % 3) - 1;
      r.parameters = {-1.2e6 * (1 + 1e-3 * static_cast<double>(i)), 0.5 / static_cast<double>(i + 1)};
      r.specs = {static_cast<std::uint8_t>(r.settled ? 1 : 0), 0};
      if (r.status != StudyStatus::ok)
        r.reason = std::string(i % 7 + 1, 'x') + " failed at sample " + std::to_string(i);
      rows.push_back(r);
    }
  return rows;
}

void expect_same(const StudyRow& a, const StudyRow& b, const std::string& where) {
  EXPECT_EQ(a.sample, b.sample) << where;
  EXPECT_EQ(a.controller, b.controller) << where;
  EXPECT_EQ(a.run_case, b.run_case) << where;
  EXPECT_EQ(a.status, b.status) << where;
  EXPECT_EQ(a.settled, b.settled) << where;
  EXPECT_EQ(bits(a.settling_time_s), bits(b.settling_time_s)) << where;
  EXPECT_EQ(bits(a.overshoot), bits(b.overshoot)) << where;
  EXPECT_EQ(bits(a.iae), bits(b.iae)) << where;
  EXPECT_EQ(bits(a.peak_abs_u), bits(b.peak_abs_u)) << where;
  EXPECT_EQ(bits(a.saturated_time_s), bits(b.saturated_time_s)) << where;
  EXPECT_EQ(a.switches, b.switches) << where;
  ASSERT_EQ(a.parameters.size(), b.parameters.size()) << where;
  for (std::size_t j = 0; j < a.parameters.size(); ++j)
    EXPECT_EQ(bits(a.parameters[j]), bits(b.parameters[j])) << where << " parameter " << j;
  EXPECT_EQ(a.specs, b.specs) << where;
  EXPECT_EQ(a.reason, b.reason) << where;
}

const std::string kIdentity = "pztsim 0.test\nname: study\nmontecarlo:\n  seed: 7\n";

/// Writes samples 0 … n−1 and returns the journal's bytes after each record (the
/// header alone first).
std::vector<std::size_t> write_journal(const fs::path& p, std::uint64_t n) {
  std::vector<std::size_t> ends;
  StudyJournal j(p, kIdentity, 1e9);
  ends.push_back(fs::file_size(p));
  for (std::uint64_t i = 0; i < n; ++i) {
    const auto rows = rows_of(i);
    j.append(i, rows);
    ends.push_back(fs::file_size(p));
  }
  return ends;
}

TEST(StudyJournal, RowsComeBackBitForBitInSampleOrder) {
  TempDir dir("journal");
  const fs::path p = dir / "s.h5.journal";
  EXPECT_EQ(journal_path(dir / "s.h5"), p);
  write_journal(p, 12);
  std::uint64_t expect = 0;
  const JournalScan scan = read_journal(p, kIdentity, [&](std::uint64_t i, std::span<const StudyRow> rows) {
    ASSERT_EQ(i, expect++);
    const auto want = rows_of(i);
    ASSERT_EQ(rows.size(), want.size());
    for (std::size_t r = 0; r < rows.size(); ++r)
      expect_same(rows[r], want[r], "sample " + std::to_string(i) + " row " + std::to_string(r));
  });
  EXPECT_EQ(scan.samples, 12u);
  EXPECT_EQ(expect, 12u);
  EXPECT_EQ(scan.identity, kIdentity);
  EXPECT_EQ(scan.valid_bytes, fs::file_size(p));
  EXPECT_EQ(scan.dropped_bytes, 0u);
  EXPECT_EQ(scan.dropped_why, "");
}

// A SIGKILL can cut a write anywhere: for every cut length, the scan recovers the
// records wholly before the cut, and a journal continued from there and completed is
// the same, byte for byte, as one that was never cut.
TEST(StudyJournal, ACutAtAnyByteRecoversTheWholeRecordsAndContinuesToTheSameBytes) {
  TempDir dir("journal");
  const fs::path whole = dir / "whole.journal";
  const std::vector<std::size_t> ends = write_journal(whole, 4);
  const std::string bytes = slurp(whole);
  ASSERT_EQ(bytes.size(), ends.back());
  const fs::path cut = dir / "cut.journal";
  for (std::size_t len = ends.front(); len <= bytes.size(); ++len) {
    spit(cut, bytes.substr(0, len));
    std::uint64_t whole_records = 0;
    while (whole_records + 1 < ends.size() && ends[whole_records + 1] <= len) ++whole_records;
    const JournalScan scan = read_journal(cut, kIdentity, nullptr);
    ASSERT_EQ(scan.samples, whole_records) << "cut at " << len;
    ASSERT_EQ(scan.valid_bytes, ends[whole_records]) << "cut at " << len;
    ASSERT_EQ(scan.dropped_bytes, len - ends[whole_records]) << "cut at " << len;
    if (scan.dropped_bytes > 0) {
      EXPECT_NE(scan.dropped_why.find("is cut short"), std::string::npos) << scan.dropped_why;
    }
    {
      StudyJournal j(cut, scan, 1e9);
      EXPECT_EQ(j.samples(), whole_records);
      for (std::uint64_t i = whole_records; i < 4; ++i) {
        const auto rows = rows_of(i);
        j.append(i, rows);
      }
    }
    ASSERT_EQ(slurp(cut), bytes) << "cut at " << len;
  }
}

TEST(StudyJournal, ADamagedRecordEndsThePrefix) {
  TempDir dir("journal");
  const fs::path p = dir / "s.journal";
  const std::vector<std::size_t> ends = write_journal(p, 5);
  const std::string bytes = slurp(p);
  // One bit flipped inside the payload of record 2 (sample 2), then the tag of record 3.
  for (const auto& [at, why] : std::vector<std::pair<std::size_t, std::string>>{
           {ends[2] + 30, "fails its CRC-32 check"}, {ends[3], "does not start with a record tag"}}) {
    std::string damaged = bytes;
    damaged[at] = static_cast<char>(damaged[at] ^ 0x10);
    spit(p, damaged);
    std::uint64_t visited = 0;
    const JournalScan scan = read_journal(p, kIdentity, [&](std::uint64_t, std::span<const StudyRow>) { ++visited; });
    const std::uint64_t record = at == ends[3] ? 3 : 2;
    EXPECT_EQ(scan.samples, record) << why;
    EXPECT_EQ(visited, record) << why;
    EXPECT_EQ(scan.valid_bytes, ends[record]) << why;
    EXPECT_EQ(scan.dropped_bytes, bytes.size() - ends[record]) << why;
    EXPECT_NE(scan.dropped_why.find(why), std::string::npos) << scan.dropped_why;
    EXPECT_NE(scan.dropped_why.find("at byte " + std::to_string(ends[record])), std::string::npos) << scan.dropped_why;
  }
}

TEST(StudyJournal, AnotherStudysJournalIsRefusedNamingTheFirstLineThatDiffers) {
  TempDir dir("journal");
  const fs::path p = dir / "s.journal";
  write_journal(p, 2);
  std::uint64_t visited = 0;
  try {
    read_journal(p, "pztsim 0.test\nname: study\nmontecarlo:\n  seed: 8\n",
                 [&](std::uint64_t, std::span<const StudyRow>) { ++visited; });
    FAIL() << "no error";
  } catch (const OutputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("is the journal of another study"), std::string::npos) << m;
    EXPECT_NE(m.find("line 4 of the study's identity reads '  seed: 8' now and '  seed: 7' in the journal"),
              std::string::npos)
        << m;
  }
  EXPECT_EQ(visited, 0u);
  // An empty expectation reads any study's journal.
  EXPECT_EQ(read_journal(p, "", nullptr).samples, 2u);
}

TEST(StudyJournal, AFileThatIsNoJournalIsRefusedSayingWhy) {
  TempDir dir("journal");
  const fs::path p = dir / "s.journal";
  write_journal(p, 1);
  const std::string bytes = slurp(p);
  std::string bad_crc = bytes;
  bad_crc[20] = static_cast<char>(bad_crc[20] ^ 1);  // inside the identity text
  for (const auto& [content, why] : std::vector<std::pair<std::string, std::string>>{
           {"", "it does not start with PZTSJRN2"},
           {"\x89HDF\r\n\x1a\n and more", "it does not start with PZTSJRN2"},
           {bytes.substr(0, 12), "its header is cut short"},
           {bad_crc, "its header fails its CRC-32 check"}}) {
    spit(p, content);
    try {
      read_journal(p, kIdentity, nullptr);
      ADD_FAILURE() << "no error for: " << why;
    } catch (const OutputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("is not the journal of a pztsim study: " + why), std::string::npos) << m;
      EXPECT_NE(m.find(p.string()), std::string::npos) << m;
    }
  }
  fs::remove(p);
  try {
    read_journal(p, kIdentity, nullptr);
    ADD_FAILURE() << "no error for a missing file";
  } catch (const OutputError& e) {
    EXPECT_NE(std::string(e.what()).find("open failed for '" + p.string() + "'"), std::string::npos) << e.what();
  }
}

TEST(StudyJournal, AppendKeepsSampleOrderAndRemoveDeletes) {
  TempDir dir("journal");
  const fs::path p = dir / "s.journal";
  StudyJournal j(p, kIdentity);
  const auto r0 = rows_of(0), r1 = rows_of(1);
  EXPECT_THROW(j.append(1, r1), OutputError);  // sample 0 is due
  EXPECT_THROW(j.append(0, r1), OutputError);  // rows of sample 1 in the record of sample 0
  j.append(0, r0);
  j.sync();
  EXPECT_EQ(j.samples(), 1u);
  EXPECT_EQ(read_journal(p, kIdentity, nullptr).samples, 1u);
  j.remove();
  EXPECT_FALSE(fs::exists(p));
  EXPECT_THROW(j.append(1, r1), OutputError);
}

// The records a study sends between MPI ranks: several samples in one message come
// back in order, and a damaged or misplaced one is an error naming it.
TEST(StudyJournal, RecordsEncodeAndDecodeAsMessages) {
  std::string msg;
  for (std::uint64_t i = 40; i < 43; ++i) {
    const auto rows = rows_of(i);
    msg += encode_record(i, rows);
  }
  std::uint64_t expect = 40;
  EXPECT_EQ(decode_records(msg, 40, "message",
                           [&](std::uint64_t i, std::span<const StudyRow> rows) {
                             ASSERT_EQ(i, expect++);
                             const auto want = rows_of(i);
                             ASSERT_EQ(rows.size(), want.size());
                             for (std::size_t r = 0; r < rows.size(); ++r)
                               expect_same(rows[r], want[r], "sample " + std::to_string(i));
                           }),
            3u);
  EXPECT_EQ(decode_records("", 7, "empty", nullptr), 0u);
  try {
    decode_records(msg, 41, "message from rank 1", nullptr);
    ADD_FAILURE() << "no error";
  } catch (const OutputError& e) {
    EXPECT_NE(
        std::string(e.what()).find("message from rank 1: the record at byte 0 holds sample 40 where sample 41 was due"),
        std::string::npos)
        << e.what();
  }
  std::string cut = msg.substr(0, msg.size() - 1);
  EXPECT_THROW(decode_records(cut, 40, "cut", nullptr), OutputError);
}

}  // namespace
}  // namespace test_study_journal
}  // namespace pztsim::output
