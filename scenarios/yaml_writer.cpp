#include "scenarios/yaml_writer.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "scenarios/yaml_messages.hpp"

namespace pztsim::scenario::detail {
namespace {

/// A text as an entry of a flow list: plain when that reads back as the same string
/// (a letter, digit or '_' first, then also . / + ^ -, and no null spelling:
/// `position`, `m/s`, `1/s^2`), else double-quoted.
std::string flow_scalar(const std::string& s) {
  const auto word = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  };
  bool plain = !s.empty() && word(s.front()) && s != "null" && s != "Null" && s != "NULL";
  for (char c : s) plain = plain && (word(c) || c == '.' || c == '/' || c == '+' || c == '^' || c == '-');
  return plain ? s : double_quoted(s);
}

std::string unit_comment(Unit unit, double x) {
  if (unit == Unit::Dimensionless) return "";
  std::string c = "  # " + std::string(si_symbol(unit));
  if (unit == Unit::AngularFrequency) {
    char buf[48];
    std::snprintf(buf, sizeof buf, " (%.6g Hz)", x / (2 * std::numbers::pi));
    c += buf;
  }
  return c;
}

std::string list_text(const std::vector<double>& v) {
  std::string out = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += format_number(v[i]);
  }
  return out + "]";
}

}  // namespace

void Writer::number(std::string_view key, double& x, Unit unit, const Constraint&, std::string_view, Need) {
  line(std::string(key) + ": " + format_number(x) + unit_comment(unit, x));
}

void Writer::optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint&,
                             std::string_view) {
  if (x) line(std::string(key) + ": " + format_number(*x) + unit_comment(unit, *x));
}

void Writer::boolean(std::string_view key, bool& x, std::string_view) {
  line(std::string(key) + ": " + (x ? "true" : "false"));
}

void Writer::text(std::string_view key, std::string& x, Charset c, std::string_view, Need) {
  // A key that must not be empty and is empty was not given (an optional text with no
  // default, such as montecarlo.parameters[i].mean): left out, it reads back unset.
  if (x.empty() && c == Charset::nonempty) return;
  line(std::string(key) + ": " + double_quoted(x));
}

void Writer::choice(std::string_view key, std::string& x, const Choices&, std::string_view, Need) {
  line(std::string(key) + ": " + x);
}

void Writer::numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint&, std::string_view) {
  line(std::string(key) + ": " + list_text(x) + (x.empty() ? "" : unit_comment(unit, x.front())));
}

void Writer::texts(std::string_view key, std::vector<std::string>& x, Charset, std::string_view) {
  std::string l = "[";
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (i) l += ", ";
    l += flow_scalar(x[i]);
  }
  line(std::string(key) + ": " + l + "]");
}

void Writer::matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape, std::string_view, Need) {
  if (!x) return;
  std::string m = "[";
  for (Eigen::Index r = 0; r < x->rows(); ++r) {
    std::vector<double> row(static_cast<std::size_t>(x->cols()));
    for (Eigen::Index c = 0; c < x->cols(); ++c) row[static_cast<std::size_t>(c)] = (*x)(r, c);
    if (r) m += ", ";
    m += list_text(row);
  }
  line(std::string(key) + ": " + m + "]");
}

void Writer::line(const std::string& s) {
  if (dash_) {
    out += std::string(static_cast<std::size_t>(indent_ - 2), ' ') + "- " + s + "\n";
    dash_ = false;
  } else {
    out += std::string(static_cast<std::size_t>(indent_), ' ') + s + "\n";
  }
}

}  // namespace pztsim::scenario::detail
