#pragma once
/// \file
/// A small JSON emitter for `pztsim design --json`: objects, arrays, strings,
/// numbers (shortest round-trip text; NaN and infinity become null), booleans,
/// and Eigen matrices as nested lists row by row.

#include <Eigen/Dense>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

namespace pztsim::cli {

class Json {
 public:
  void begin_object() { open('{'); }
  void end_object() { close('}'); }
  void begin_array() { open('['); }
  void end_array() { close(']'); }
  void key(const std::string& k) {
    comma();
    string_value(k);
    out_ += ':';
    after_key_ = true;
  }
  void value(const std::string& s) {
    comma();
    string_value(s);
  }
  void value(const char* s) { value(std::string(s)); }
  void value(bool b) {
    comma();
    out_ += b ? "true" : "false";
  }
  void value(int v) {
    comma();
    out_ += std::to_string(v);
  }
  void value(double v) {
    comma();
    number(v);
  }
  void value(const Eigen::MatrixXd& m) {
    begin_array();
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      begin_array();
      for (Eigen::Index j = 0; j < m.cols(); ++j) value(m(i, j));
      end_array();
    }
    end_array();
  }
  /// Inserts already formatted JSON (a value) as the next value.
  void raw(const std::string& json) {
    comma();
    out_ += json;
  }
  void null() {
    comma();
    out_ += "null";
  }
  void value(const std::vector<std::string>& v) {
    begin_array();
    for (const auto& x : v) value(x);
    end_array();
  }
  void value(const Eigen::VectorXd& v) {
    begin_array();
    for (Eigen::Index j = 0; j < v.size(); ++j) value(v[j]);
    end_array();
  }
  void value(const Eigen::RowVectorXd& v) {
    begin_array();
    for (Eigen::Index j = 0; j < v.size(); ++j) value(v[j]);
    end_array();
  }
  template <class T>
  void member(const std::string& k, const T& v) {
    key(k);
    value(v);
  }
  const std::string& str() const { return out_; }

 private:
  void open(char c) {
    comma();
    out_ += c;
    first_.push_back(true);
  }
  void close(char c) {
    out_ += c;
    first_.pop_back();
  }
  void comma() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (!first_.empty()) {
      if (!first_.back()) out_ += ',';
      first_.back() = false;
    }
  }
  void number(double v) {
    if (!std::isfinite(v)) {
      out_ += "null";
      return;
    }
    char buf[64];
    auto res = std::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, res.ptr);
  }
  void string_value(const std::string& s) {
    out_ += '"';
    for (unsigned char ch : s) {
      switch (ch) {
        case '"':
          out_ += "\\\"";
          break;
        case '\\':
          out_ += "\\\\";
          break;
        case '\n':
          out_ += "\\n";
          break;
        case '\t':
          out_ += "\\t";
          break;
        case '\r':
          out_ += "\\r";
          break;
        default:
          if (ch < 0x20) {
            char b[8];
            std::snprintf(b, sizeof b, "\\u%04x", ch);
            out_ += b;
          } else {
            out_ += static_cast<char>(ch);
          }
      }
    }
    out_ += '"';
  }
  std::string out_;
  std::vector<bool> first_;
  bool after_key_ = false;
};

}  // namespace pztsim::cli
