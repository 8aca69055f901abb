#include "output/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>
#include <utility>

namespace pztsim::output {

namespace {

const char* const kDash = "\u2014";  // —

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

/// A number with up to `decimals` decimals, trailing zeros removed.
std::string trimmed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string s = buf;
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

std::string step_nm(double step_m) { return std::isfinite(step_m) ? trimmed(step_m * 1e9, 3) : "n/a"; }

}  // namespace

std::size_t display_width(const std::string& utf8) {
  std::size_t n = 0;
  for (const char c : utf8)
    if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) ++n;
  return n;
}

double ComparisonCell::end_limit_time_s() const {
  if (end_limit == "command clip") return saturated_command_s;
  if (end_limit == "DAC range") return saturated_dac_s;
  if (end_limit == "amplifier v_min" || end_limit == "amplifier v_max") return saturated_amp_range_s;
  if (end_limit == "amplifier slew") return saturated_amp_slew_s;
  return NaN;
}

/// "ends on the LIMIT (T ms on it, U ms on any limit)".
std::string end_limit_note(const std::string& limit, double on_it_s, double any_s) {
  std::string l = "ends on the " + limit;
  if (std::isfinite(on_it_s)) {
    l += " (" + trimmed(on_it_s * 1e3, 3) + " ms on it";
    if (std::isfinite(any_s) && any_s > on_it_s * (1 + 1e-12)) l += ", " + trimmed(any_s * 1e3, 3) + " ms on any limit";
    l += ")";
  }
  return l;
}

std::string cell_note(const ComparisonCell& c) {
  if (c.status == ComparisonCell::Status::missing) return "";
  std::vector<std::string> parts;
  if (c.status == ComparisonCell::Status::failed) {
    std::string f = "failed";
    if (!c.failure.empty()) f += " (" + c.failure + ")";
    if (!c.message.empty()) f += ": " + c.message;
    parts.push_back(f);
  }
  if (!c.end_limit.empty()) parts.push_back(end_limit_note(c.end_limit, c.end_limit_time_s(), c.saturated_time_s));
  for (const auto& w : c.warnings) parts.push_back("warning: " + w);
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : "; ") + p;
  return out;
}

std::string run_report(const RunRecord& r) {
  const std::string who = r.controller + " on " + r.case_name;
  std::string out;
  if (r.status != "ok") {
    out += "pztsim: error: " + who + ": the run failed";
    if (!r.failure.empty()) out += " (" + r.failure + ")";
    if (!r.message.empty()) out += ": " + r.message;
    out += "\n";
  }
  for (const auto& w : r.warnings) out += "pztsim: warning: " + who + ": " + w + "\n";
  if (!r.end_limit.empty()) {
    ComparisonCell c;
    c.end_limit = r.end_limit;
    c.saturated_command_s = r.metrics.saturated_command_s;
    c.saturated_dac_s = r.metrics.saturated_dac_s;
    c.saturated_amp_range_s = r.metrics.saturated_amp_range_s;
    c.saturated_amp_slew_s = r.metrics.saturated_amp_slew_s;
    out += "pztsim: warning: " + who + ": the run " +
           end_limit_note(r.end_limit, c.end_limit_time_s(), r.metrics.saturated_time_s) + "\n";
  }
  return out;
}

ComparisonTable make_comparison(const std::vector<RunRecord>& runs, const std::vector<std::string>& controller_order,
                                const std::vector<std::string>& case_order, const std::string& baseline) {
  std::map<std::pair<std::string, std::string>, const RunRecord*> by_key;  // (case, controller)
  std::string settle_on = "y";
  for (const auto& run : runs) {
    if (run.metrics.settle_on == "y_meas") settle_on = "y_meas";
    const auto key = std::make_pair(run.case_name, run.controller);
    if (!by_key.emplace(key, &run).second)
      throw OutputError("make_comparison: two runs of controller '" + run.controller + "' on case '" + run.case_name +
                        "' ('" + by_key[key]->id + "' and '" + run.id + "')");
  }

  const auto cell_of = [](const RunRecord* run) {
    ComparisonCell c;
    if (run == nullptr) return c;
    const Metrics& m = run->metrics;
    c.warnings = run->warnings;
    c.end_limit = run->end_limit;
    // The time on the limits is kept for a failed run too: its note names the
    // limit it stopped on. The other metrics of a failed run are left out.
    c.saturated_time_s = m.saturated_time_s;
    c.saturated_command_s = m.saturated_command_s;
    c.saturated_dac_s = m.saturated_dac_s;
    c.saturated_amp_range_s = m.saturated_amp_range_s;
    c.saturated_amp_slew_s = m.saturated_amp_slew_s;
    if (run->status != "ok") {
      c.status = ComparisonCell::Status::failed;
      c.message = run->message;
      c.failure = run->failure;
      return c;
    }
    c.status = ComparisonCell::Status::ok;
    c.settled = m.settled && std::isfinite(m.settling_time_s);
    c.settling_time_s = c.settled ? m.settling_time_s : NaN;
    c.overshoot = m.overshoot;
    c.iae = m.iae;
    c.peak_abs_u = m.peak_abs_u;
    c.switches = m.switches;
    return c;
  };
  const auto find = [&by_key](const std::string& case_name, const std::string& controller) -> const RunRecord* {
    const auto it = by_key.find({case_name, controller});
    return it == by_key.end() ? nullptr : it->second;
  };

  ComparisonTable table;
  table.controllers = controller_order;
  table.settle_on = settle_on;
  table.baseline = baseline;
  for (const auto& case_name : case_order) {
    ComparisonRow row;
    row.case_name = case_name;
    for (const auto& run : runs) {
      if (run.case_name == case_name) {
        row.step_m = run.step_m;
        row.case_type = run.case_type;
        break;
      }
    }
    const ComparisonCell base = cell_of(find(case_name, baseline));
    const bool base_ran = base.status == ComparisonCell::Status::ok;
    if (base_ran) row.baseline_settled = base.settled;
    const bool base_ok = base_ran && base.settled && base.settling_time_s > 0;
    for (const auto& controller : controller_order) {
      ComparisonCell c = cell_of(find(case_name, controller));
      const bool here = controller != baseline && c.status == ComparisonCell::Status::ok && c.settled;
      if (here && base_ok)
        c.improvement_pct = 100.0 * (base.settling_time_s - c.settling_time_s) / base.settling_time_s;
      c.baseline_not_settled = here && base_ran && !base.settled;
      row.cells.push_back(std::move(c));
    }
    table.rows.push_back(std::move(row));
  }
  return table;
}

// ---------------------------------------------------------------------------
// text table
// ---------------------------------------------------------------------------
namespace {

struct Column {
  std::string header;
  bool right = true;  ///< right-aligned (numbers)
  std::vector<std::string> cells;
  std::size_t width() const {
    std::size_t w = display_width(header);
    for (const auto& c : cells) w = std::max(w, display_width(c));
    return w;
  }
};

struct Block {
  std::string title;  ///< controller name, over the block
  std::vector<Column> columns;
};

std::string pad(const std::string& s, std::size_t width, bool right) {
  const std::size_t w = display_width(s);
  const std::string fill(width > w ? width - w : 0, ' ');
  return right ? fill + s : s + fill;
}

/// Truncates to `width` display columns, ending in "…" when cut.
std::string fit(const std::string& s, std::size_t width) {
  if (display_width(s) <= width) return s;
  std::string out;
  std::size_t w = 0;
  for (std::size_t i = 0; i < s.size();) {
    std::size_t len = 1;
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0xF0)
      len = 4;
    else if (c >= 0xE0)
      len = 3;
    else if (c >= 0xC0)
      len = 2;
    if (w + 1 >= width) break;
    out += s.substr(i, len);
    ++w;
    i += len;
  }
  return out + "\u2026";
}

constexpr const char* kInBlock = " ";
constexpr const char* kBetween = "   ";

const char* const kBaselineNotSettled = "b.n.s.";

/// n as superscript digits (¹, ², … ¹⁰), the marker of note n.
std::string superscript(std::size_t n) {
  static const char* const digits[] = {"\u2070", "\u00B9", "\u00B2", "\u00B3", "\u2074",
                                       "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
  std::string out;
  for (const char d : std::to_string(n)) out += digits[d - '0'];
  return out;
}

/// The note number of each cell (0: no note), row by row, then by controller:
/// the reading order of the table.
using NoteNumbers = std::vector<std::vector<std::size_t>>;

std::vector<Block> build_blocks(const ComparisonTable& table, bool with_iae, const NoteNumbers& notes) {
  std::vector<Block> blocks;
  Block lead;
  Column c_case{"case", false, {}}, c_step{"step[nm]", true, {}};
  for (const auto& row : table.rows) {
    c_case.cells.push_back(row.case_name);
    // A case beyond a step has no step: its type, and its metrics per segment below.
    c_step.cells.push_back(row.case_type == "step" ? step_nm(row.step_m) : row.case_type);
  }
  lead.columns = {c_case, c_step};
  blocks.push_back(std::move(lead));

  for (std::size_t k = 0; k < table.controllers.size(); ++k) {
    const bool is_base = table.controllers[k] == table.baseline;
    Block b;
    b.title = table.controllers[k] + (is_base ? " (baseline)" : "");
    Column ts{"ts[ms]", true, {}}, os{"OS[%]", true, {}}, iae{"IAE[nm\u00B7ms]", true, {}}, sw{"sw", true, {}},
        imp{"\u0394[%]", true, {}};
    std::vector<std::string> marks;
    for (std::size_t r = 0; r < table.rows.size(); ++r) {
      const ComparisonCell& c = table.rows[r].cells[k];
      marks.push_back(notes[r][k] > 0 ? superscript(notes[r][k]) : "");
      switch (c.status) {
        case ComparisonCell::Status::missing:
        case ComparisonCell::Status::failed:
          ts.cells.emplace_back(c.status == ComparisonCell::Status::failed ? "failed" : "n/a");
          os.cells.emplace_back("");
          iae.cells.emplace_back("");
          sw.cells.emplace_back("");
          break;
        case ComparisonCell::Status::ok:
          ts.cells.push_back(c.settled ? fmt("%.3f", c.settling_time_s * 1e3) : kDash);
          os.cells.push_back(std::isfinite(c.overshoot) ? fmt("%.1f", c.overshoot * 100) : kDash);
          iae.cells.push_back(std::isfinite(c.iae) ? fmt("%.1f", c.iae * 1e12) : kDash);
          sw.cells.push_back(std::to_string(c.switches));
          break;
      }
      imp.cells.push_back(c.improvement_pct        ? fmt("%.1f", *c.improvement_pct)
                          : c.baseline_not_settled ? kBaselineNotSettled
                                                   : kDash);
    }
    // The markers follow the ts value, left-aligned in a space of their own so
    // that the values stay aligned on their last digit.
    std::size_t mark_width = 0;
    for (const auto& m : marks) mark_width = std::max(mark_width, display_width(m));
    for (std::size_t r = 0; r < marks.size(); ++r) ts.cells[r] += pad(marks[r], mark_width, false);
    if (mark_width > 0) ts.header += std::string(mark_width, ' ');
    b.columns = {ts, os};
    if (with_iae) b.columns.push_back(iae);
    b.columns.push_back(sw);
    if (!is_base) b.columns.push_back(imp);
    blocks.push_back(std::move(b));
  }
  return blocks;
}

std::size_t block_width(const Block& b) {
  std::size_t w = 0;
  for (const auto& c : b.columns) w += c.width();
  return w + (b.columns.size() - 1) * display_width(kInBlock);
}

std::size_t total_width(const std::vector<Block>& blocks) {
  std::size_t w = 0;
  for (const auto& b : blocks) w += block_width(b);
  return w + (blocks.size() - 1) * display_width(kBetween);
}

/// Appends `text` to `out` wrapped at `width` columns, at the spaces; the first
/// line starts with `first`, the others with `indent`.
void wrap(std::string& out, const std::string& text, std::size_t width, const std::string& indent,
          const std::string& first = "") {
  std::istringstream words(text);
  std::string word, line = first;
  bool fresh = true;  // nothing but the indent on the line yet
  while (words >> word) {
    if (!fresh && display_width(line) + 1 + display_width(word) > width) {
      out += line + "\n";
      line = indent;
      fresh = true;
    }
    line += (fresh ? "" : " ") + word;
    fresh = false;
  }
  if (!fresh) out += line + "\n";
}

}  // namespace

std::string format_table(const ComparisonTable& table, std::size_t max_width) {
  // The notes: one per run that failed, ends on a limit or has warnings.
  NoteNumbers numbers(table.rows.size(), std::vector<std::size_t>(table.controllers.size(), 0));
  std::vector<std::string> notes;
  bool any_bns = false;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const ComparisonRow& row = table.rows[r];
    for (std::size_t k = 0; k < table.controllers.size() && k < row.cells.size(); ++k) {
      any_bns |= row.cells[k].baseline_not_settled;
      const std::string note = cell_note(row.cells[k]);
      if (note.empty()) continue;
      notes.push_back(table.controllers[k] + " on " + row.case_name + ": " + note);
      numbers[r][k] = notes.size();
    }
  }

  // Preferred layouts first: with IAE and whole controller names, then with
  // names cut to their block ("…"), then without the IAE columns.
  bool with_iae = true;
  std::vector<Block> blocks;
  for (const auto& [iae, widen] : {std::pair{true, true}, {true, false}, {false, true}, {false, false}}) {
    with_iae = iae;
    blocks = build_blocks(table, iae, numbers);
    if (widen) {
      // Widen a block whose controller name is longer than its columns.
      for (auto& b : blocks) {
        const std::size_t w = block_width(b), tw = display_width(b.title);
        if (tw > w) b.columns.front().header.insert(0, std::string(tw - w, ' '));
      }
    }
    if (total_width(blocks) <= max_width) break;
  }

  std::string out;
  // Line 1: controller names over their blocks.
  std::string titles, headers, rule;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const Block& b = blocks[i];
    const std::size_t w = block_width(b);
    const std::string sep = i == 0 ? "" : kBetween;
    titles += sep;
    titles += pad(fit(b.title, w), w, false);
    std::string h;
    for (std::size_t j = 0; j < b.columns.size(); ++j) {
      const Column& c = b.columns[j];
      if (j > 0) h += kInBlock;
      h += pad(c.header, c.width(), c.right);
    }
    headers += sep;
    headers += h;
    rule += sep;
    rule += std::string(w, '-');
  }
  const auto rstrip = [](std::string s) {
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
  };
  out += rstrip(titles) + "\n" + rstrip(headers) + "\n" + rule + "\n";
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    std::string line;
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      const Block& b = blocks[i];
      line += i == 0 ? "" : kBetween;
      for (std::size_t j = 0; j < b.columns.size(); ++j) {
        const Column& c = b.columns[j];
        if (j > 0) line += kInBlock;
        line += pad(c.cells[r], c.width(), c.right);
      }
    }
    out += rstrip(line) + "\n";
  }

  const std::size_t width = std::max<std::size_t>(std::min(max_width, std::max<std::size_t>(rule.size(), 60)), 40);
  std::string legend =
      table.settle_on == "y_meas"
          ? "ts: settling time [ms] judged on the measured position y_meas (metrics.settle_on; on the true position "
            "y it is settling_time_true_s in the file), \u2014 = not settled by the end of the run; OS: overshoot [% "
            "of the step];"
          : "ts: settling time [ms], \u2014 = not settled by the end of the run; OS: overshoot [% of the step];";
  if (with_iae) legend += " IAE: \u222B|y \u2212 r| dt [nm\u00B7ms];";
  legend += " sw: level switches;";
  if (!table.baseline.empty()) {
    legend += " \u0394: improvement in settling time over " + table.baseline + ", 100\u00B7(ts_" + table.baseline +
              " \u2212 ts)/ts_" + table.baseline + " [%], \u2014 where either has not settled";
    legend += any_bns ? ", " + std::string(kBaselineNotSettled) + " where " + table.baseline +
                            " has not settled and this controller has (its ts is beside it);"
                      : ";";
  }
  legend += " failed: the run failed; n/a: no run.";
  bool beyond_steps = false;
  for (const auto& row : table.rows) beyond_steps = beyond_steps || row.case_type != "step";
  if (beyond_steps)
    legend +=
        " A case beyond a step (its type in the step column) has its ts and OS per segment, in the table "
        "below; its IAE is over the run.";
  if (!notes.empty())
    // No-break spaces (U+00A0) keep the markers on one line of the legend.
    legend +=
        " \u00B9\u00A0\u00B2\u00A0\u2026: see the note of that number below (failures, limits the run ends on, "
        "warnings).";
  if (!with_iae) legend += " IAE is left out to fit " + std::to_string(max_width) + " columns (see the CSV).";
  wrap(out, legend, width, "  ");
  if (!notes.empty()) {
    out += "notes:\n";
    for (std::size_t i = 0; i < notes.size(); ++i) {
      const std::string mark = superscript(i + 1);
      wrap(out, mark + " " + notes[i], width, std::string(3 + display_width(mark), ' '), "  ");
    }
  }
  return out;
}

// ---------------------------------------------------------------------------
// CSV
// ---------------------------------------------------------------------------
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string csv_number(double v) { return std::isfinite(v) ? fmt("%.10g", v) : ""; }

}  // namespace

const std::vector<std::string> kCsvColumns = {
    // The columns of earlier versions, in their order.
    "case", "step_nm", "controller", "status", "settled", "settling_time_ms", "overshoot_pct", "iae_nm_ms", "switches",
    "improvement_pct", "message",
    // Appended.
    "baseline_settled", "peak_abs_u_nm", "saturated_time_ms", "saturated_command_ms", "saturated_dac_ms",
    "saturated_amp_range_ms", "saturated_amp_slew_ms", "end_limit", "failure", "warnings", "scenario", "seed"};

namespace {

/// Writes `text` to `file` + ".partial" and renames it to `file`; `who` names the
/// writer in the OutputError.
void write_text_atomically(const std::string& text, const std::filesystem::path& file, const char* who) {
  std::filesystem::path partial = file;
  partial += ".partial";
  bool ok = false;
  {
    std::ofstream out(partial, std::ios::binary | std::ios::trunc);
    if (out) {
      out.write(text.data(), static_cast<std::streamsize>(text.size()));
      out.close();
      ok = !out.fail();
    }
  }
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(partial, ec);
    throw OutputError(std::string(who) + ": cannot write '" + partial.string() + "' (for '" + file.string() + "')");
  }
  std::error_code ec;
  std::filesystem::rename(partial, file, ec);
  if (ec) {
    std::error_code ec2;
    std::filesystem::remove(partial, ec2);
    throw OutputError(std::string(who) + ": rename of '" + partial.string() + "' to '" + file.string() +
                      "' failed: " + ec.message());
  }
}

}  // namespace

void write_csv(const ComparisonTable& table, const std::filesystem::path& file) {
  std::ostringstream s;
  for (std::size_t i = 0; i < kCsvColumns.size(); ++i) s << (i ? "," : "") << kCsvColumns[i];
  s << '\n';
  for (const auto& row : table.rows) {
    for (std::size_t k = 0; k < table.controllers.size() && k < row.cells.size(); ++k) {
      const ComparisonCell& c = row.cells[k];
      const bool ok = c.status == ComparisonCell::Status::ok;
      const auto metric = [ok](double v, double scale) { return ok ? csv_number(v * scale) : std::string(); };
      std::string warnings;
      for (const auto& w : c.warnings) warnings += (warnings.empty() ? "" : " | ") + w;
      const std::vector<std::string> fields = {
          row.case_name,
          csv_number(row.step_m * 1e9),
          table.controllers[k],
          ok                                           ? "ok"
          : c.status == ComparisonCell::Status::failed ? "failed"
                                                       : "missing",
          ok ? (c.settled ? "1" : "0") : "",
          ok && c.settled ? csv_number(c.settling_time_s * 1e3) : "",
          metric(c.overshoot, 100),
          metric(c.iae, 1e12),
          ok ? std::to_string(c.switches) : "",
          c.improvement_pct ? csv_number(*c.improvement_pct) : "",
          c.status == ComparisonCell::Status::failed ? c.message : "",
          row.baseline_settled ? (*row.baseline_settled ? "1" : "0") : "",
          metric(c.peak_abs_u, 1e9),
          metric(c.saturated_time_s, 1e3),
          metric(c.saturated_command_s, 1e3),
          metric(c.saturated_dac_s, 1e3),
          metric(c.saturated_amp_range_s, 1e3),
          metric(c.saturated_amp_slew_s, 1e3),
          c.end_limit,
          c.failure,
          warnings,
          table.scenario,
          std::to_string(table.seed),
      };
      for (std::size_t i = 0; i < fields.size(); ++i) s << (i ? "," : "") << csv_field(fields[i]);
      s << '\n';
    }
  }

  write_text_atomically(s.str(), file, "write_csv");
}

std::string format_segment_table(const std::vector<RunRecord>& runs, const std::vector<std::string>& controller_order,
                                 const std::vector<std::string>& case_order) {
  std::vector<std::vector<std::string>> lines;
  const auto num = [](const char* f, double v) { return std::isfinite(v) ? fmt(f, v) : std::string(); };
  for (const auto& kname : case_order) {
    // The segments of the case: those of its first run that has them.
    std::size_t count = 0;
    for (const auto& r : runs)
      if (r.case_name == kname) count = std::max(count, r.segments.size());
    for (std::size_t j = 0; j < count; ++j)
      for (const auto& cname : controller_order)
        for (const auto& r : runs) {
          if (r.case_name != kname || r.controller != cname) continue;
          std::vector<std::string> row{kname, std::to_string(j + 1), "", cname};
          if (r.status != "ok" || j >= r.segments.size()) {
            row.push_back("failed");
            lines.push_back(row);
            continue;
          }
          const SegmentMetrics& m = r.segments[j];
          row[2] = m.kind;
          const bool stair = m.kind == "stair";
          row.push_back(stair ? (m.settled ? num("%.4g", m.settling_time_s * 1e3) : "\u2014") : "");
          row.push_back(stair ? num("%.3g", m.overshoot * 100) : "");
          row.push_back(num("%.4g", m.iae * 1e12));
          row.push_back(num("%.4g", m.rms_error * 1e9));
          row.push_back(num("%.4g", m.peak_error * 1e9));
          row.push_back(num("%.5g", m.gain));
          row.push_back(num("%.4g", m.phase_deg));
          lines.push_back(row);
        }
  }
  if (lines.empty()) return "";
  const std::vector<std::string> head{"case",    "seg",      "kind", "controller", "ts[ms]", "OS[%]", "IAE[nm\u00b7ms]",
                                      "rms[nm]", "peak[nm]", "gain", "phase[deg]"};
  std::vector<std::size_t> width(head.size());
  for (std::size_t c = 0; c < head.size(); ++c) width[c] = display_width(head[c]);
  for (const auto& l : lines)
    for (std::size_t c = 0; c < l.size(); ++c) width[c] = std::max(width[c], display_width(l[c]));
  std::ostringstream os;
  const auto put = [&](const std::vector<std::string>& l) {
    std::string line;
    for (std::size_t c = 0; c < l.size(); ++c) {
      const std::size_t pad = width[c] - display_width(l[c]);
      // Text columns left-aligned, numbers right-aligned.
      if (c < 4)
        line += l[c] + std::string(pad, ' ');
      else
        line += std::string(pad, ' ') + l[c];
      if (c + 1 < l.size()) line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    os << line << "\n";
  };
  os << "\nPer segment (ts from the segment's start; rms and peak of y - r over its window):\n";
  put(head);
  for (const auto& l : lines) put(l);
  return os.str();
}

const std::vector<std::string> kSegmentCsvColumns = {
    "case",          "case_type", "controller",   "status",        "segment", "kind",
    "t_start_ms",    "t_end_ms",  "r_from_nm",    "r_to_nm",       "settled", "settling_time_ms",
    "overshoot_pct", "iae_nm_ms", "rms_error_nm", "peak_error_nm", "gain",    "phase_deg"};

bool write_segment_csv(const std::vector<RunRecord>& runs, const std::vector<std::string>& controller_order,
                       const std::vector<std::string>& case_order, const std::filesystem::path& file) {
  bool any = false;
  for (const auto& r : runs) any = any || r.case_type != "step";
  if (!any) return false;
  std::ostringstream s;
  for (std::size_t i = 0; i < kSegmentCsvColumns.size(); ++i) s << (i ? "," : "") << kSegmentCsvColumns[i];
  s << '\n';
  for (const auto& kname : case_order)
    for (const auto& cname : controller_order)
      for (const auto& r : runs) {
        if (r.case_name != kname || r.controller != cname || r.case_type == "step") continue;
        if (r.status != "ok" || r.segments.empty()) {
          const std::vector<std::string> f{kname, r.case_type, cname, "failed"};
          for (std::size_t i = 0; i < kSegmentCsvColumns.size(); ++i)
            s << (i ? "," : "") << (i < f.size() ? csv_field(f[i]) : "");
          s << '\n';
          continue;
        }
        for (const auto& m : r.segments) {
          const bool stair = m.kind == "stair";
          const std::vector<std::string> f{
              kname,
              r.case_type,
              cname,
              "ok",
              std::to_string(m.index),
              m.kind,
              csv_number(m.t_start * 1e3),
              csv_number(m.t_end * 1e3),
              csv_number(m.r_from * 1e9),
              csv_number(m.r_to * 1e9),
              stair ? (m.settled ? "1" : "0") : "",
              stair && m.settled ? csv_number(m.settling_time_s * 1e3) : "",
              stair ? csv_number(m.overshoot * 100) : "",
              csv_number(m.iae * 1e12),
              csv_number(m.rms_error * 1e9),
              csv_number(m.peak_error * 1e9),
              csv_number(m.gain),
              csv_number(m.phase_deg),
          };
          for (std::size_t i = 0; i < f.size(); ++i) s << (i ? "," : "") << csv_field(f[i]);
          s << '\n';
        }
      }
  write_text_atomically(s.str(), file, "write_segment_csv");
  return true;
}

}  // namespace pztsim::output
