#include "scenarios/design_memo.hpp"

#include <bit>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace pztsim::scenario {

namespace {

/// The inputs of one nsc::design call, every bit of them, as a key: two calls with the
/// same key get the same design (nsc::design is a pure function of its inputs).
class DesignKey {
 public:
  DesignKey(const nsc::DesignModel& m, double u_bar, double y_r, const nsc::DesignSpec& d) {
    // A field added to DesignSpec must be added to the key too (or the memo would hand
    // out a design made for other inputs): the size check below then fails to compile.
    static_assert(sizeof(nsc::DesignSpec) == 152, "nsc::DesignSpec changed: add its new fields to DesignKey");
    matrix(m.A), matrix(m.B), matrix(m.C);
    num(u_bar), num(y_r);
    opt(d.omega), opt(d.zeta);
    num(d.Q.has_value() ? 1.0 : 0.0);
    if (d.Q) matrix(*d.Q);
    num(d.r);
    num(static_cast<double>(d.interim_rho.size()));
    for (const double v : d.interim_rho) num(v);
    num(d.interim_count), num(d.levels_only_zero), num(d.increase_omega), num(d.omega_growth);
    num(d.omega_max_iterations), num(d.rho_margin);
    opt(d.rho_n);
    num(d.warn_only);
  }
  bool operator==(const DesignKey& o) const { return bits_ == o.bits_; }

 private:
  void num(double v) { bits_.push_back(std::bit_cast<std::uint64_t>(v)); }
  void opt(const std::optional<double>& v) {
    num(v.has_value() ? 1.0 : 0.0);
    if (v) num(*v);
  }
  template <class M>
  void matrix(const M& a) {
    num(static_cast<double>(a.rows())), num(static_cast<double>(a.cols()));
    for (Eigen::Index i = 0; i < a.size(); ++i) num(a.data()[i]);
  }
  std::vector<std::uint64_t> bits_;
};

std::mutex design_memo_mutex;
std::deque<std::pair<DesignKey, nsc::Design>> design_memo;  ///< newest first

}  // namespace

nsc::Design memoised_design(const nsc::DesignModel& m, double u_bar, double y_r, const nsc::DesignSpec& d) {
  DesignKey key(m, u_bar, y_r, d);
  {
    const std::lock_guard<std::mutex> lock(design_memo_mutex);
    for (const auto& [k, design] : design_memo)
      if (k == key) return design;
  }
  nsc::Design design = nsc::design(m, u_bar, y_r, d);
  const std::lock_guard<std::mutex> lock(design_memo_mutex);
  design_memo.emplace_front(std::move(key), design);
  if (design_memo.size() > 64) design_memo.pop_back();
  return design;
}

void clear_design_memo() {
  const std::lock_guard<std::mutex> lock(design_memo_mutex);
  design_memo.clear();
}

}  // namespace pztsim::scenario
