#pragma once
/// \file
/// The journal of a Monte Carlo study: an append-only log of the finished samples,
/// beside the study file (FILE.journal), from which `pztsim montecarlo --resume`
/// continues a study that was stopped, interrupted or killed.
///
/// Why a journal. An HDF5 1.10 file is not safe against a SIGKILL or a power cut
/// during a metadata write: the file can be left unreadable. The journal holds the
/// same rows in a format where damage can only be at the end and is detected:
///
///   header   "PZTSJRN2" | u64 n | n bytes: the study's identity text | u32 CRC-32 of the text
///   record   u32 0x4C504D53 ("SMPL") | u64 sample | u32 rows | u32 m | m bytes: the rows | u32 CRC-32
///            of (sample, rows, m, the bytes)
///
/// Records are appended in sample order (0, 1, 2, …), one per sample with all of its
/// rows. The CRC-32 is Boost.CRC's crc_32_type (the polynomial of zlib and PNG).
/// Numbers are stored in the machine's byte order and floats as their bits: the
/// journal is read back by the same binary on the same machine kind, as the table's
/// identity already assumes (docs/hdf5-format.md).
///
/// Reading stops at the first record that is torn (a write cut short) or damaged (a
/// CRC that does not match, a sample out of order, a row that does not parse): what
/// comes before it is the recovered prefix, and appending resumes there. So a crash
/// loses at most the records written since the last fsync.
///
/// Durability. append() writes each record with write(2) at once, so a SIGKILL loses
/// nothing that append() returned from (the kernel holds it); it calls fdatasync(2)
/// when `sync_interval_s` has passed since the last one, so a power cut loses at most
/// that interval's samples. sync() forces one. Errors throw OutputError naming the
/// call, the path and the system's reason.
///
/// The identity text names what the rows depend on (study.hpp: study_identity): a
/// journal is continued only by the study that wrote it.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include "output/study_writer.hpp"

namespace pztsim::output {

/// FILE.journal for the study file FILE.
std::filesystem::path journal_path(const std::filesystem::path& study_file);

/// Where two identity texts first differ: "line K of the study's identity reads 'A'
/// now and 'B' in the journal" (`where` replaces "the journal").
std::string identity_difference(const std::string& now, const std::string& recorded,
                                const std::string& where = "the journal");

/// What read_journal() found.
struct JournalScan {
  std::string identity;             ///< the header's identity text
  std::uint64_t samples = 0;        ///< whole records read: samples 0 … samples − 1
  std::uint64_t valid_bytes = 0;    ///< the length of the header and those records
  std::uint64_t dropped_bytes = 0;  ///< what follows them: a torn or damaged tail (0 if none)
  std::string dropped_why;          ///< why the tail was dropped ("" if none)
};

/// Reads the journal: checks the header, then hands each whole record's rows, in
/// sample order, to `visit` (which may be empty). `expected_identity`, if not empty,
/// must equal the header's text, or nothing is visited and OutputError says which
/// line differs first. Throws OutputError for a file that cannot be read or whose
/// header is not a journal's.
JournalScan read_journal(const std::filesystem::path& journal, const std::string& expected_identity,
                         const std::function<void(std::uint64_t sample, std::span<const StudyRow> rows)>& visit);

/// The bytes of one record (the format above) holding `rows` of `sample`. The
/// messages of a study run under MPI carry the same records.
std::string encode_record(std::uint64_t sample, std::span<const StudyRow> rows);
/// Decodes the whole records of `bytes`, which must hold samples first, first + 1, …
/// in order, handing each to `visit`; returns their count. Throws OutputError, `what`
/// first, at a record that is cut short, damaged or out of order.
std::uint64_t decode_records(std::string_view bytes, std::uint64_t first, const std::string& what,
                             const std::function<void(std::uint64_t sample, std::span<const StudyRow> rows)>& visit);

class StudyJournal {
 public:
  /// Starts a journal: a new file (any old one is replaced) holding the header.
  StudyJournal(const std::filesystem::path& journal, const std::string& identity, double sync_interval_s = 2.0);
  /// Continues the journal that `scan` read: cuts the file to scan.valid_bytes and
  /// appends after it, from sample scan.samples.
  StudyJournal(const std::filesystem::path& journal, const JournalScan& scan, double sync_interval_s = 2.0);
  /// Closes the file (keeps it).
  ~StudyJournal();
  StudyJournal(const StudyJournal&) = delete;
  StudyJournal& operator=(const StudyJournal&) = delete;

  /// Appends the record of `sample`, which must be the next one (throws OutputError
  /// otherwise, as for rows whose sample field is not `sample`).
  void append(std::uint64_t sample, std::span<const StudyRow> rows);
  /// Samples recorded so far.
  std::uint64_t samples() const { return next_; }
  /// fdatasync now.
  void sync();
  /// Closes and deletes the journal (a study that finished has no use for it).
  void remove();

 private:
  void write_all(const std::string& bytes);
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t next_ = 0;
  double interval_s_;
  double last_sync_s_;
  std::string buffer_;
};

}  // namespace pztsim::output
