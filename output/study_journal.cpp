#include "output/study_journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <boost/crc.hpp>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "output/run_record.hpp"

namespace pztsim::output {
namespace {

/// Version 2: rows carry rms_error, peak_error, gain and phase_deg (the segment columns).
constexpr char kMagic[8] = {'P', 'Z', 'T', 'S', 'J', 'R', 'N', '2'};
constexpr std::uint32_t kRecordTag = 0x4C504D53u;  // "SMPL" read as little-endian bytes
constexpr std::size_t kRecordHead = 4 + 8 + 4 + 4;

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::uint32_t crc32(const char* p, std::size_t n) {
  boost::crc_32_type c;
  c.process_bytes(p, n);
  return c.checksum();
}

[[noreturn]] void fail_errno(const std::string& call, const std::filesystem::path& p, int err) {
  throw OutputError(call + " failed for '" + p.string() + "': " + std::strerror(err));
}

template <class T>
void put(std::string& b, T v) {
  char raw[sizeof(T)];
  std::memcpy(raw, &v, sizeof(T));
  b.append(raw, sizeof(T));
}

/// Reads fixed-size values from a byte range; ok() turns false on the first read past
/// the end, after which every read gives 0.
class Cursor {
 public:
  Cursor(const char* p, std::size_t n) : p_(p), n_(n) {}
  template <class T>
  T get() {
    T v{};
    if (!ok_ || n_ - at_ < sizeof(T)) {
      ok_ = false;
      return v;
    }
    std::memcpy(&v, p_ + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  std::string bytes(std::size_t k) {
    if (!ok_ || n_ - at_ < k) {
      ok_ = false;
      return {};
    }
    std::string s(p_ + at_, k);
    at_ += k;
    return s;
  }
  bool ok() const { return ok_; }
  std::size_t at() const { return at_; }
  std::size_t left() const { return n_ - at_; }

 private:
  const char* p_;
  std::size_t n_, at_ = 0;
  bool ok_ = true;
};

void put_row(std::string& b, const StudyRow& r) {
  put<std::uint32_t>(b, r.controller);
  put<std::uint32_t>(b, r.run_case);
  put<std::uint8_t>(b, static_cast<std::uint8_t>(r.status));
  put<std::uint8_t>(b, r.settled ? 1 : 0);
  for (double v : {r.settling_time_s, r.overshoot, r.iae, r.peak_abs_u, r.saturated_time_s, r.rms_error, r.peak_error,
                   r.gain, r.phase_deg})
    put<double>(b, v);
  put<std::int32_t>(b, r.switches);
  put<std::uint32_t>(b, static_cast<std::uint32_t>(r.parameters.size()));
  for (double v : r.parameters) put<double>(b, v);
  put<std::uint32_t>(b, static_cast<std::uint32_t>(r.specs.size()));
  b.append(reinterpret_cast<const char*>(r.specs.data()), r.specs.size());
  put<std::uint32_t>(b, static_cast<std::uint32_t>(r.reason.size()));
  b.append(r.reason);
}

/// One row, or false if the bytes do not hold one.
bool get_row(Cursor& c, std::uint64_t sample, StudyRow& r) {
  r.sample = sample;
  r.controller = c.get<std::uint32_t>();
  r.run_case = c.get<std::uint32_t>();
  const auto status = c.get<std::uint8_t>();
  if (status > static_cast<std::uint8_t>(StudyStatus::unstable)) return false;
  r.status = static_cast<StudyStatus>(status);
  const auto settled = c.get<std::uint8_t>();
  if (settled > 1) return false;
  r.settled = settled == 1;
  r.settling_time_s = c.get<double>();
  r.overshoot = c.get<double>();
  r.iae = c.get<double>();
  r.peak_abs_u = c.get<double>();
  r.saturated_time_s = c.get<double>();
  r.rms_error = c.get<double>();
  r.peak_error = c.get<double>();
  r.gain = c.get<double>();
  r.phase_deg = c.get<double>();
  r.switches = c.get<std::int32_t>();
  const auto np = c.get<std::uint32_t>();
  if (!c.ok() || np > c.left() / sizeof(double)) return false;
  r.parameters.resize(np);
  for (auto& v : r.parameters) v = c.get<double>();
  const auto ns = c.get<std::uint32_t>();
  if (!c.ok() || ns > c.left()) return false;
  const std::string specs = c.bytes(ns);
  r.specs.assign(specs.begin(), specs.end());
  const auto nr = c.get<std::uint32_t>();
  if (!c.ok() || nr > c.left()) return false;
  r.reason = c.bytes(nr);
  return c.ok();
}

/// Reads the record at the cursor into `rows`. Returns "" when it is whole and holds
/// sample `expect`, else why not (the cursor is then anywhere).
std::string next_record(Cursor& c, const char* base, std::uint64_t expect, std::vector<StudyRow>& rows) {
  const std::size_t start = c.at();
  const auto tag = c.get<std::uint32_t>();
  const auto sample = c.get<std::uint64_t>();
  const auto nrows = c.get<std::uint32_t>();
  const auto m = c.get<std::uint32_t>();
  if (!c.ok() || c.left() < std::size_t{m} + 4) return "is cut short";
  if (tag != kRecordTag) return "does not start with a record tag";
  const std::string payload = c.bytes(m);
  const auto check = c.get<std::uint32_t>();
  if (check != crc32(base + start + 4, kRecordHead - 4 + m)) return "fails its CRC-32 check";
  if (sample != expect)
    return "holds sample " + std::to_string(sample) + " where sample " + std::to_string(expect) + " was due";
  Cursor pc(payload.data(), payload.size());
  rows.assign(nrows, StudyRow{});
  bool good = true;
  for (auto& r : rows) good = good && get_row(pc, sample, r);
  if (!good || pc.left() != 0) return "does not hold the rows it declares";
  return "";
}

}  // namespace

std::string identity_difference(const std::string& here, const std::string& there, const std::string& where) {
  std::istringstream a(here), b(there);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
    if (!ga && !gb) return "the texts differ only in their line ends";
    if (!ga) la = "(end)";
    if (!gb) lb = "(end)";
    if (!ga || !gb || la != lb)
      return "line " + std::to_string(line) + " of the study's identity reads '" + la + "' now and '" + lb + "' in " +
             where;
  }
}

std::filesystem::path journal_path(const std::filesystem::path& study_file) {
  return std::filesystem::path(study_file) += ".journal";
}

JournalScan read_journal(const std::filesystem::path& journal, const std::string& expected_identity,
                         const std::function<void(std::uint64_t sample, std::span<const StudyRow> rows)>& visit) {
  std::ifstream in(journal, std::ios::binary);
  if (!in) fail_errno("open", journal, errno);
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) fail_errno("read", journal, errno);

  const auto not_a_journal = [&](const std::string& why) -> OutputError {
    return OutputError("'" + journal.string() + "' is not the journal of a pztsim study: " + why);
  };
  Cursor c(data.data(), data.size());
  const std::string magic = c.bytes(sizeof kMagic);
  if (!c.ok() || std::memcmp(magic.data(), kMagic, sizeof kMagic) != 0)
    throw not_a_journal(std::string(data, 0, 7) == "PZTSJRN"
                            ? "it is a journal of an older pztsim (" + std::string(data, 0, 8) +
                                  ", this one writes PZTSJRN2): run the study again without --resume"
                            : std::string("it does not start with PZTSJRN2"));
  const auto n = c.get<std::uint64_t>();
  if (!c.ok() || n > c.left()) throw not_a_journal("its header is cut short");
  JournalScan scan;
  scan.identity = c.bytes(static_cast<std::size_t>(n));
  const auto crc = c.get<std::uint32_t>();
  if (!c.ok()) throw not_a_journal("its header is cut short");
  if (crc != crc32(scan.identity.data(), scan.identity.size()))
    throw not_a_journal("its header fails its CRC-32 check");
  if (!expected_identity.empty() && expected_identity != scan.identity)
    throw OutputError(
        "'" + journal.string() +
        "' is the journal of another study (another scenario, seed, sample count for lhs, grid or saltelli, "
        "--set, or pztsim version): " +
        identity_difference(expected_identity, scan.identity));
  scan.valid_bytes = c.at();

  std::vector<StudyRow> rows;
  while (c.left() > 0) {
    const std::size_t start = c.at();
    if (const std::string why = next_record(c, data.data(), scan.samples, rows); !why.empty()) {
      scan.dropped_bytes = data.size() - start;
      scan.dropped_why = "the record at byte " + std::to_string(start) + " " + why;
      break;
    }
    if (visit) visit(scan.samples, rows);
    ++scan.samples;
    scan.valid_bytes = c.at();
  }
  return scan;
}

StudyJournal::StudyJournal(const std::filesystem::path& journal, const std::string& identity, double sync_interval_s)
    : path_(journal), interval_s_(sync_interval_s), last_sync_s_(now_s()) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) fail_errno("open", path_, errno);
  std::string head(kMagic, sizeof kMagic);
  put<std::uint64_t>(head, identity.size());
  head += identity;
  put<std::uint32_t>(head, crc32(identity.data(), identity.size()));
  write_all(head);
  sync();
}

StudyJournal::StudyJournal(const std::filesystem::path& journal, const JournalScan& scan, double sync_interval_s)
    : path_(journal), next_(scan.samples), interval_s_(sync_interval_s), last_sync_s_(now_s()) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) fail_errno("open", path_, errno);
  if (::ftruncate(fd_, static_cast<off_t>(scan.valid_bytes)) != 0 ||
      ::lseek(fd_, static_cast<off_t>(scan.valid_bytes), SEEK_SET) < 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail_errno("ftruncate", path_, err);
  }
  sync();
}

StudyJournal::~StudyJournal() {
  if (fd_ >= 0) ::close(fd_);
}

void StudyJournal::write_all(const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      fail_errno("write", path_, errno);
    }
    done += static_cast<std::size_t>(w);
  }
}

void StudyJournal::append(std::uint64_t sample, std::span<const StudyRow> rows) {
  if (fd_ < 0) throw OutputError("the journal '" + path_.string() + "' is closed");
  if (sample != next_)
    throw OutputError("the journal '" + path_.string() + "' expects sample " + std::to_string(next_) + ", not sample " +
                      std::to_string(sample));
  for (const auto& r : rows)
    if (r.sample != sample)
      throw OutputError("the journal '" + path_.string() + "': a row of sample " + std::to_string(r.sample) +
                        " in the record of sample " + std::to_string(sample));
  buffer_ = encode_record(sample, rows);
  write_all(buffer_);
  ++next_;
  if (now_s() - last_sync_s_ >= interval_s_) sync();
}

void StudyJournal::sync() {
  if (fd_ < 0) return;
  if (::fdatasync(fd_) != 0) fail_errno("fdatasync", path_, errno);
  last_sync_s_ = now_s();
}

void StudyJournal::remove() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  std::filesystem::remove(path_, ec);
  if (ec) throw OutputError("remove failed for '" + path_.string() + "': " + ec.message());
}

std::string encode_record(std::uint64_t sample, std::span<const StudyRow> rows) {
  std::string payload;
  for (const auto& r : rows) put_row(payload, r);
  std::string b;
  b.reserve(kRecordHead + payload.size() + 4);
  put<std::uint32_t>(b, kRecordTag);
  put<std::uint64_t>(b, sample);
  put<std::uint32_t>(b, static_cast<std::uint32_t>(rows.size()));
  put<std::uint32_t>(b, static_cast<std::uint32_t>(payload.size()));
  b += payload;
  put<std::uint32_t>(b, crc32(b.data() + 4, b.size() - 4));
  return b;
}

std::uint64_t decode_records(std::string_view bytes, std::uint64_t first, const std::string& what,
                             const std::function<void(std::uint64_t sample, std::span<const StudyRow> rows)>& visit) {
  Cursor c(bytes.data(), bytes.size());
  std::vector<StudyRow> rows;
  std::uint64_t n = 0;
  while (c.left() > 0) {
    const std::size_t start = c.at();
    if (const std::string why = next_record(c, bytes.data(), first + n, rows); !why.empty())
      throw OutputError(what + ": the record at byte " + std::to_string(start) + " " + why);
    if (visit) visit(first + n, rows);
    ++n;
  }
  return n;
}

}  // namespace pztsim::output
