#include "output/unit_algebra.hpp"

#include <algorithm>
#include <utility>
#include <vector>

namespace pztsim::output {

namespace {

using UnitFactors = std::vector<std::pair<std::string, int>>;

/// Parses "a^2*b/c" into factors; false if the text is not of that form.
bool parse_unit(const std::string& text, UnitFactors& out) {
  out.clear();
  std::size_t i = 0;
  int sign = 1;
  const auto add = [&out](const std::string& name, int e) {
    if (name == "1" || e == 0) return;
    for (auto& f : out) {
      if (f.first == name) {
        f.second += e;
        return;
      }
    }
    out.emplace_back(name, e);
  };
  if (text.empty()) return false;
  while (i < text.size()) {
    std::size_t j = i;
    while (j < text.size() && text[j] != '*' && text[j] != '/' && text[j] != '^') ++j;
    std::string name = text.substr(i, j - i);
    if (name.empty() || name.find_first_of(" ()") != std::string::npos) return false;
    int e = 1;
    if (j < text.size() && text[j] == '^') {
      std::size_t k = j + 1;
      if (k < text.size() && text[k] == '-') ++k;
      const std::size_t digits = k;
      while (k < text.size() && text[k] >= '0' && text[k] <= '9') ++k;
      if (k == digits || k - digits > 3) return false;
      e = std::stoi(text.substr(j + 1, k - j - 1));
      j = k;
    }
    add(name, sign * e);
    if (j == text.size()) break;
    if (text[j] != '*' && text[j] != '/') return false;
    sign = text[j] == '/' ? -1 : 1;
    i = j + 1;
    if (i == text.size()) return false;
  }
  return true;
}

std::string format_unit(const UnitFactors& f) {
  const auto factor = [](const std::pair<std::string, int>& p, int e) {
    return e == 1 ? p.first : p.first + "^" + std::to_string(e);
  };
  std::string num, den;
  int nden = 0;
  for (const auto& p : f) {
    if (p.second > 0) num += (num.empty() ? "" : "*") + factor(p, p.second);
  }
  for (const auto& p : f) {
    if (p.second < 0) {
      den += (den.empty() ? "" : "*") + factor(p, -p.second);
      ++nden;
    }
  }
  if (num.empty()) num = "1";
  if (den.empty()) return num;
  return num + "/" + (nden > 1 ? "(" + den + ")" : den);
}

UnitFactors combine(const UnitFactors& a, const UnitFactors& b, int sign_a, int sign_b) {
  UnitFactors out;
  const auto add = [&out](const std::string& name, int e) {
    for (auto& f : out) {
      if (f.first == name) {
        f.second += e;
        return;
      }
    }
    out.emplace_back(name, e);
  };
  for (const auto& p : a) add(p.first, sign_a * p.second);
  for (const auto& p : b) add(p.first, sign_b * p.second);
  out.erase(std::remove_if(out.begin(), out.end(), [](const auto& p) { return p.second == 0; }), out.end());
  return out;
}

}  // namespace

std::string unit_quotient(const std::string& num, const std::string& den) {
  UnitFactors a, b;
  if (parse_unit(num, a) && parse_unit(den, b)) return format_unit(combine(a, b, 1, -1));
  return "(" + num + ")/(" + den + ")";
}

std::string unit_inverse_product(const std::string& a, const std::string& b) {
  UnitFactors fa, fb;
  if (parse_unit(a, fa) && parse_unit(b, fb)) return format_unit(combine(fa, fb, -1, -1));
  return "1/((" + a + ")*(" + b + "))";
}

}  // namespace pztsim::output
