#pragma once
/// \file
/// The scenario schema: plain structs with defaults (all values SI) and, for each,
/// one `visit` function that declares its keys once. The same visit drives the YAML
/// reader, the resolved-YAML writer, `--set`, path access for Monte Carlo and the
/// `pztsim list` parameter listing (loader.hpp, params.hpp). docs/scenario-format.md
/// describes the file format.
///
/// Visitor protocol. A visitor `v` offers the calls below; `key` is the YAML key
/// relative to the current section, `doc` a one-line meaning. A reading visitor
/// assigns the reference before the call returns, so a visit can branch on a value
/// it has just visited (the `type` keys, `switching`, `anti_windup`, `state_source`,
/// the presence of `A` or `Q`): keys of a branch not taken are unknown keys.
///
///   v.number(key, double&, Unit, Constraint, doc, Need = optional)
///   v.optional_number(key, std::optional<double>&, Unit, Constraint, doc)
///   v.integer(key, Int&, Constraint, doc)                   Int: int, long, uint64_t
///   v.boolean(key, bool&, doc)                               true | false
///   v.text(key, std::string&, Charset, doc, Need = optional)
///   v.choice(key, std::string&, const Choices&, doc, Need = optional)     Choices: {options...} or a registry's list
///   v.numbers(key, std::vector<double>&, Unit, Constraint (each), doc)
///   v.texts(key, std::vector<std::string>&, Charset (each), doc)
///   v.matrix(key, std::optional<Eigen::MatrixXd>&, Shape, doc, Need = optional)
///   v.section(key, body, doc, Need = optional)     body(): visits the keys of a nested mapping
///   v.list(key, std::vector<Item>&, ListRule, doc, Need = optional)   visit(v, item) per entry
///   v.excluded(key, reason)       the key must not be written here (reason says why)
///   v.check(ok, key_path, message)  a cross-field rule; when !ok, message() is the
///                                 text after the key path ("= 0 violates tf > 0 ...").
///                                 key_path is relative to the current section and
///                                 names the key whose position the error reports.
///   v.check_pair(ok, key_a, message_a, key_b, message_b)  a rule between two keys (params.hpp)
///
/// A choice whose values are an enum of core/ (solver.type, solver.chatter.policy) is
/// declared with choice(v, key, E&, EnumNames, doc): the visitors see the name, the
/// scenario holds the enum. The keys of each plant and controller type are declared
/// by the type's row in the registry (scenarios/registry.hpp), through KeyVisitor.

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "controllers/cnf.hpp"
#include "controllers/mpc.hpp"
#include "controllers/nsc_controller.hpp"
#include "controllers/pid.hpp"
#include "controllers/precompensator.hpp"
#include "controllers/ptos.hpp"
#include "controllers/state_observer.hpp"
#include "core/enum_names.hpp"
#include "core/simulator.hpp"
#include "core/text.hpp"
#include "models/amplifier.hpp"
#include "models/bouc_wen.hpp"
#include "models/flexure.hpp"
#include "models/prandtl_ishlinskii.hpp"
#include "models/prandtl_ishlinskii_fit.hpp"
#include "models/sensor.hpp"
#include "scenarios/units.hpp"

namespace pztsim::scenario {

/// Whether a key must be written.
enum class Need { optional, required };

/// The characters a text value may use.
enum class Charset {
  any,         ///< any string, also empty
  nonempty,    ///< any non-empty string
  identifier,  ///< [A-Za-z0-9_]+
  name,        ///< [A-Za-z0-9_-]+
  label,       ///< [A-Za-z0-9_.+-]+
};

/// The expected shape of a matrix; a flat list is read as a column for `column`
/// and as a row for `row`, a single number as a 1×1 matrix.
enum class Shape { square, column, row };

/// Rules of a list: its least length, and the key a bare scalar entry stands for
/// (`cases: ["500 nm"]` is `cases: [{step: "500 nm"}]`).
struct ListRule {
  std::size_t min_size = 0;
  const char* scalar_key = nullptr;
};

/// The values a choice allows, in the order its messages list them: a braced list
/// ({"none", "plant"}), the names of an EnumNames table, or a registry's list
/// (scenarios/registry.hpp). It holds views of the names, which must outlive it.
class Choices {
 public:
  Choices(std::initializer_list<std::string_view> list) : names_(list) {}
  template <std::size_t N>
  Choices(const std::array<std::string_view, N>& list) : names_(list.begin(), list.end()) {}
  Choices(const std::vector<std::string_view>& list) : names_(list) {}
  auto begin() const { return names_.begin(); }
  auto end() const { return names_.end(); }
  std::size_t size() const { return names_.size(); }

 private:
  std::vector<std::string_view> names_;
};

inline bool charset_allows(Charset c, std::string_view s) {
  if (c == Charset::any) return true;
  if (s.empty()) return false;
  if (c == Charset::nonempty) return true;
  for (char ch : s) {
    const bool alnum = (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_';
    const bool ok = alnum || (ch == '-' && (c == Charset::name || c == Charset::label)) ||
                    ((ch == '.' || ch == '+') && c == Charset::label);
    if (!ok) return false;
  }
  return true;
}

inline std::string_view charset_rule(Charset c) {
  switch (c) {
    case Charset::any:
      return "any text";
    case Charset::nonempty:
      return "non-empty text";
    case Charset::identifier:
      return "[A-Za-z0-9_]+";
    case Charset::name:
      return "[A-Za-z0-9_-]+";
    case Charset::label:
      return "[A-Za-z0-9_.+-]+";
  }
  return "";
}

// ---------------------------------------------------------------------------------
// The visitor protocol behind virtual functions
// ---------------------------------------------------------------------------------

/// The calls of the visitor protocol behind virtual functions (section takes its body
/// as a std::function, check its message as a std::function; list takes the one item
/// type a type's keys use, the flexure modes), so that keys can be declared by a
/// function that is not a template: the schema of a plant or controller type in the
/// registry (scenarios/registry.hpp), or a test's own keys run through the loader's
/// visitors (read_keys and write_keys in loader.hpp, describe_keys in params.hpp).
/// KeyVisitorFor<V> forwards every call to the visitor V, unchanged.
class KeyVisitor {
 public:
  virtual ~KeyVisitor() = default;
  virtual void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view doc,
                      Need need = Need::optional) = 0;
  virtual void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                               std::string_view doc) = 0;
  virtual void integer(std::string_view key, int& x, const Constraint& c, std::string_view doc) = 0;
  virtual void integer(std::string_view key, long& x, const Constraint& c, std::string_view doc) = 0;
  virtual void integer(std::string_view key, std::uint64_t& x, const Constraint& c, std::string_view doc) = 0;
  virtual void boolean(std::string_view key, bool& x, std::string_view doc) = 0;
  virtual void text(std::string_view key, std::string& x, Charset cs, std::string_view doc,
                    Need need = Need::optional) = 0;
  virtual void choice(std::string_view key, std::string& x, const Choices& options, std::string_view doc,
                      Need need = Need::optional) = 0;
  virtual void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& each,
                       std::string_view doc) = 0;
  virtual void texts(std::string_view key, std::vector<std::string>& x, Charset each, std::string_view doc) = 0;
  virtual void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view doc,
                      Need need = Need::optional) = 0;
  virtual void section(std::string_view key, const std::function<void()>& body, std::string_view doc,
                       Need need = Need::optional) = 0;
  virtual void list(std::string_view key, std::vector<FlexureMode>& items, ListRule rule, std::string_view doc,
                    Need need = Need::optional) = 0;
  virtual void excluded(std::string_view key, std::string_view reason) = 0;
  virtual void check(bool ok, std::string_view key_path, const std::function<std::string()>& message) = 0;
  virtual void check_pair(bool ok, std::string_view key_a, const std::function<std::string()>& message_a,
                          std::string_view key_b, const std::function<std::string()>& message_b) = 0;
};

/// A KeyVisitor that forwards every call to a visitor of the protocol.
template <class V>
class KeyVisitorFor final : public KeyVisitor {
 public:
  explicit KeyVisitorFor(V& v) : v_(v) {}
  void number(std::string_view key, double& x, Unit unit, const Constraint& c, std::string_view doc,
              Need need = Need::optional) override {
    v_.number(key, x, unit, c, doc, need);
  }
  void optional_number(std::string_view key, std::optional<double>& x, Unit unit, const Constraint& c,
                       std::string_view doc) override {
    v_.optional_number(key, x, unit, c, doc);
  }
  void integer(std::string_view key, int& x, const Constraint& c, std::string_view doc) override {
    v_.integer(key, x, c, doc);
  }
  void integer(std::string_view key, long& x, const Constraint& c, std::string_view doc) override {
    v_.integer(key, x, c, doc);
  }
  void integer(std::string_view key, std::uint64_t& x, const Constraint& c, std::string_view doc) override {
    v_.integer(key, x, c, doc);
  }
  void boolean(std::string_view key, bool& x, std::string_view doc) override { v_.boolean(key, x, doc); }
  void text(std::string_view key, std::string& x, Charset cs, std::string_view doc,
            Need need = Need::optional) override {
    v_.text(key, x, cs, doc, need);
  }
  void choice(std::string_view key, std::string& x, const Choices& options, std::string_view doc,
              Need need = Need::optional) override {
    v_.choice(key, x, options, doc, need);
  }
  void numbers(std::string_view key, std::vector<double>& x, Unit unit, const Constraint& each,
               std::string_view doc) override {
    v_.numbers(key, x, unit, each, doc);
  }
  void texts(std::string_view key, std::vector<std::string>& x, Charset each, std::string_view doc) override {
    v_.texts(key, x, each, doc);
  }
  void matrix(std::string_view key, std::optional<Eigen::MatrixXd>& x, Shape shape, std::string_view doc,
              Need need = Need::optional) override {
    v_.matrix(key, x, shape, doc, need);
  }
  void section(std::string_view key, const std::function<void()>& body, std::string_view doc,
               Need need = Need::optional) override {
    v_.section(key, body, doc, need);
  }
  void list(std::string_view key, std::vector<FlexureMode>& items, ListRule rule, std::string_view doc,
            Need need = Need::optional) override {
    v_.list(key, items, rule, doc, need);
  }
  void excluded(std::string_view key, std::string_view reason) override { v_.excluded(key, reason); }
  void check(bool ok, std::string_view key_path, const std::function<std::string()>& message) override {
    v_.check(ok, key_path, message);
  }
  void check_pair(bool ok, std::string_view key_a, const std::function<std::string()>& message_a,
                  std::string_view key_b, const std::function<std::string()>& message_b) override {
    v_.check_pair(ok, key_a, message_a, key_b, message_b);
  }

 private:
  V& v_;
};

/// A choice held as an enum of core/: the visitors see its name from `names`.
template <class V, class E, std::size_t N>
void choice(V& v, std::string_view key, E& x, const EnumNames<E, N>& names, std::string_view doc,
            Need need = Need::optional) {
  std::string name(names.name(x));
  v.choice(key, name, Choices(names.names), doc, need);
  if (const auto e = names.find(name)) x = *e;
}

/// The parameters of a plant or controller type added to the registry at run time
/// (scenarios/registry.hpp): one object of the type's own parameter struct P (any
/// default-constructible, copyable struct), held behind a copyable, type-erased
/// handle. The type's schema declares P's keys into use<P>(); its factory reads
/// get<P>(). The built-in types keep their fields in ControllerSpec and PlantSpec.
class TypeParams {
 public:
  TypeParams() = default;
  TypeParams(const TypeParams& o) : p_(o.p_ ? o.p_->clone() : nullptr) {}
  TypeParams& operator=(const TypeParams& o) {
    if (this != &o) p_ = o.p_ ? o.p_->clone() : nullptr;
    return *this;
  }
  TypeParams(TypeParams&&) noexcept = default;
  TypeParams& operator=(TypeParams&&) noexcept = default;
  ~TypeParams() = default;

  /// The P held, made (default values) when nothing or another struct is held.
  template <class P>
  P& use() {
    if (auto* h = dynamic_cast<Holder<P>*>(p_.get())) return h->value;
    auto h = std::make_unique<Holder<P>>();
    P& value = h->value;
    p_ = std::move(h);
    return value;
  }
  /// The P held, or nullptr.
  template <class P>
  const P* find() const {
    const auto* h = dynamic_cast<const Holder<P>*>(p_.get());
    return h ? &h->value : nullptr;
  }
  bool empty() const { return p_ == nullptr; }

 private:
  struct Base {
    virtual ~Base() = default;
    virtual std::unique_ptr<Base> clone() const = 0;
  };
  template <class P>
  struct Holder final : Base {
    P value{};
    std::unique_ptr<Base> clone() const override { return std::make_unique<Holder<P>>(*this); }
  };
  std::unique_ptr<Base> p_;
};

// ---------------------------------------------------------------------------------
// The schema
// ---------------------------------------------------------------------------------

/// The names of the controllers' enums in scenario files (the choices below).
inline constexpr EnumNames<PidTiming, 2> kPidTimingNames{{PidTiming::Continuous, PidTiming::Sampled},
                                                         {"continuous", "sampled"}};
/// AntiWindup::None is plain pid: not a value of pid_aw's anti_windup key.
inline constexpr EnumNames<AntiWindup, 3> kAntiWindupNames{
    {AntiWindup::BackCalculation, AntiWindup::Conditional, AntiWindup::Clamping},
    {"back_calculation", "conditional", "clamping"}};
inline constexpr EnumNames<NscSwitching, 2> kNscSwitchingNames{{NscSwitching::LatchInward, NscSwitching::Hysteresis},
                                                               {"latch_inward", "hysteresis"}};
inline constexpr EnumNames<ObserverDesign, 2> kObserverDesignNames{{ObserverDesign::Kalman, ObserverDesign::Luenberger},
                                                                   {"kalman", "luenberger"}};

/// Design model (35) in positive-gain form
///   ẋ = A x + [0; b̃] σ(ũ),  A = [0 1; a1 a2],  y = [1 0] x,  state [m, m/s],
/// or a general n-th order model ẋ = A x + B σ(ũ), y = C x (A n×n, B n×1, C 1×n).
struct DesignModelSpec {
  double a1 = -1.1109e6;                   ///< 1/s^2
  double a2 = -1.9227e3;                   ///< 1/s
  double b_tilde = 1.1409e6;               ///< 1/s^2, > 0
  std::optional<Eigen::MatrixXd> A, B, C;  ///< all three or none
  /// fit: plant — a1, a2, b_tilde fitted to the scenario's plant, linearised at rest
  /// (controllers/model_fit.hpp: DC gain matched, relative error minimised over
  /// [fit_f_min, fit_f_max]); then H of (4) is 1/DC gain of the plant.
  std::string fit = "none";
  double fit_f_min = 1.0, fit_f_max = 1000.0;  ///< Hz, 0 < f_min < f_max
  /// A general (A, B, C): the name and unit of each state, when declared (else the
  /// units are derived where the form makes them certain, or marked unknown).
  std::vector<std::string> state_names, state_units;
};

/// Optional creep of the stage chain: a log-law fit (models/creep.hpp,
/// log_law_elements) of rate_per_decade over [t_min, t_max].
struct CreepSpec {
  bool enabled = false;
  double rate_per_decade = 0.015;     ///< 1, > 0 (0.015 = 1.5 % per decade)
  double t_min = 0.1, t_max = 100.0;  ///< s, 0 < t_min < t_max
  int per_decade = 2;                 ///< Kelvin–Voigt elements per decade, >= 1
};

/// The DSP's DAC between the outer controller and the inner loop (models/dsp.hpp),
/// in metres of position command; its rate is sampling.rate.
struct DacSpec {
  int bits = 16;                     ///< 1 … 32
  double min = -15e-6, max = 15e-6;  ///< m, min < max
  int delay_samples = 1;             ///< computation delay, whole samples, 0 … 64
};

/// The inner loop of the stage chain (controllers/precompensator.hpp).
///   integral_notch: C_in(s) = (k_i/k_p_hat) / (s (tau_a s + 1)) · N(s)
///   integral_irc:   the same integral + lag without the notch, around an integral
///                   resonant controller (controllers/irc.hpp, gain by its design rule
///                   for mode 1) that damps the flexure
///   none:           no inner loop; the outer command (m) is turned into the amplifier
///                   input by the nominal gain, u = r / k_p_hat (V)
struct InnerLoopSpec {
  std::string type = "integral_notch";  ///< integral_notch | integral_irc | none
  PrecompensatorParams pre;
  std::optional<double> k_p_hat;     ///< m/V; default gain · d · (1 − alpha) (see visit)
  double irc_d_f = 2.0;              ///< integral_irc: IRC feedthrough factor D_f, > 1
  std::string feedforward = "none";  ///< none | inverse_bouc_wen | inverse_prandtl_ishlinskii
};

/// plant.pzt with model: prandtl_ishlinskii (docs/models.md §5.10): the operator is
/// given (thresholds, weights, w0) or fitted (models/prandtl_ishlinskii_fit.hpp) to the
/// scenario's Bouc-Wen pzt over the amplifier's range with `operators` thresholds.
struct PiSpec {
  int operators = 16;              ///< 1 … 64: the fit's number of play operators
  std::vector<double> thresholds;  ///< V: given thresholds r_i (with weights and w0); empty: fitted
  std::vector<double> weights;     ///< 1, ≥ 0: the play weights w_i, one per threshold
  double w0 = 1.0;                 ///< 1, > 0: the linear weight (required with thresholds)
  double rate_gain = 0.0;          ///< s, ≥ 0: λ of the rate-dependent form (0: rate independent)
  double rate_tau = 1e-4;          ///< s, > 0: τ_q, the filter of |V̇| for the thresholds
};

/// The physical stage chain with its inner loop (models/stage_chain.hpp,
/// controllers/compensated_stage.hpp); the outer command enters through the DAC.
/// The PZT's voltage history before t = 0 (key plant.preload), whose end state is
/// the hysteretic state at rest (rest_h0). The stage is switched on at 0 V on the
/// virgin curve (h = 0); the history runs from there and ends at plant.rest. The
/// Bouc-Wen model is rate independent, so only the sequence of turning points
/// matters, not the timing.
///   demagnetised (the default): h0 = 0 at rest, the limit of ever more decaying
///          cycles about rest (with the default stage, 8 decaying full-swing cycles
///          about 50 V leave h0 = 0.20 µm, 50 leave 0.031 µm, 200 leave 0.0078 µm:
///          about 1.6 µm/N). At rest 0 V it is the virgin state itself.
///   none:  0 V → rest (the virgin curve)
///   sine:  0 V → rest, then `cycles` cycles rest ± amplitude (up first), each
///          cycle's amplitude falling linearly to amplitude/cycles with decay, and
///          back to rest: a conditioning cycle
///   path:  0 V → voltages[0] → voltages[1] → … → rest (e.g. a previous step:
///          [80 V], the stage came down from 80 V)
struct PreloadSpec {
  std::string type = "demagnetised";  ///< demagnetised | none | sine | path
  double amplitude = 0.0;             ///< V, > 0 (sine)
  int cycles = 1;                     ///< >= 1 (sine)
  bool decay = false;                 ///< sine: amplitudes falling linearly
  std::vector<double> voltages;       ///< V (path), each in [v_min, v_max]
};

/// The turning points of the history, from 0 V to rest (V).
inline std::vector<double> preload_path(const PreloadSpec& p, double rest) {
  std::vector<double> v = {0.0};
  if (p.type == "sine") {
    v.push_back(rest);
    for (int k = 0; k < p.cycles; ++k) {
      const double a = p.decay ? p.amplitude * (p.cycles - k) / p.cycles : p.amplitude;
      v.push_back(rest + a);
      v.push_back(rest - a);
    }
  } else if (p.type == "path") {
    v.insert(v.end(), p.voltages.begin(), p.voltages.end());
  }
  v.push_back(rest);
  return v;
}

/// plant.sensor's analog noise and drift (models/sensor_noise.hpp): on when any of
/// analog_noise, drift_rate, drift_walk is given; none by default.
struct SensorNoiseSpec {
  std::optional<double> rms;             ///< m, ≥ 0: analog_noise, RMS at y_analog (white part)
  std::optional<double> rate;            ///< Hz: noise_rate, default 10 × sampling.rate
  std::optional<double> flicker_corner;  ///< Hz, > 0: the 1/f corner (needs analog_noise)
  double flicker_min = 1.0;              ///< Hz, > 0: the lowest corner of the 1/f synthesis
  std::optional<double> drift_rate;      ///< m/s
  std::optional<double> drift_walk;      ///< m/√s (the walk's RMS after 1 s), ≥ 0
  bool enabled() const { return rms || drift_rate || drift_walk; }
};

struct StageChainSpec {
  /// V, in [v_min, v_max]: the PZT voltage at rest, set by the amplifier's DC offset.
  /// Position commands, steps and the position are relative to the rest position.
  /// Default 50 V, the middle of the default amplifier range −20 … 120 V, so that the
  /// travel is centred (rest: 0 V with the default preload is the chain before the
  /// operating point existed, bit for bit).
  double rest = 50.0;
  /// m, |h0| <= the Bouc-Wen bound: the hysteretic state at rest and t = 0; default
  /// that which the preload leaves (rest_h0(); 0 for the default, demagnetised).
  std::optional<double> h0;
  PreloadSpec preload;  ///< the history that leaves h0 (exclusive with pzt.h0)
  AmplifierParams amplifier;
  /// plant.pzt.model: bouc_wen (pzt) | prandtl_ishlinskii (pi, fitted to pzt by default)
  std::string pzt_model = "bouc_wen";
  BoucWenParams pzt;
  PiSpec pi;
  CreepSpec creep;
  FlexureParams flexure;
  SensorParams sensor;  ///< f_adc = sampling.rate, seed = the scenario's seed
  SensorNoiseSpec sensor_noise;
  DacSpec dac;
  InnerLoopSpec inner_loop;
};

/// The plant, with input saturation σ_p(ũ) = sgn(ũ) min(ū, |ũ|).
///   model35:           (35) in positive-gain form (keys a1, a2, b_tilde under plant)
///   plant1:            (1) P(s) = 1 / ((τ0 s + 1)^2 (τ1 s + 1)^3)
///   state_space:       ẋ = A x + B ũ, y = C x + D ũ
///   transfer_function: num/den in descending powers of s, or zeros/poles/gain
///   stage_chain:       the physical chain DAC → inner loop → amplifier → Bouc-Wen PZT
///                      → [creep] → flexure → sensor (ADC), docs/models.md
struct PlantSpec {
  std::string type = "model35";
  DesignModelSpec model35;
  double tau0 = 8.0e-4, tau1 = 3.2e-5;        ///< s, > 0
  std::optional<Eigen::MatrixXd> A, B, C, D;  ///< D optional (default 0)
  /// state_space: the name and unit of each state, when declared (n entries each).
  std::vector<std::string> state_names, state_units;
  std::vector<double> num, den, zeros, poles;  ///< zeros/poles real, in rad/s
  std::optional<double> gain;
  StageChainSpec chain;    ///< type stage_chain
  double u_bar = 12.5e-6;  ///< m, > 0
  TypeParams params;       ///< the parameters of a type added at run time (scenarios/registry.hpp)
};

/// Parameters of the `nsc` and `lq` controllers (the `lq` baseline is the level-0
/// LQ gain of the same design, without switching).
struct NscSpec {
  DesignModelSpec design_model;
  double omega = 2 * std::numbers::pi * 300;  ///< rad/s, > 0
  double zeta = 0.785;                        ///< (0, 1]
  std::optional<Eigen::MatrixXd> Q;           ///< explicit Q̄ instead of omega/zeta
  double r = 1.0;                             ///< > 0
  std::vector<double> interim_rho;            ///< nsc only, each > 0
  int interim_count = 0;                      ///< nsc only, >= 0, exclusive with interim_rho
  bool increase_omega = false;                ///< nsc only
  double rho_margin = 1e-8;                   ///< nsc only, (0, 0.1]
  std::optional<double> rho_n;                ///< nsc only, > 0: the outer level's rho instead of the least one
  std::string checks = "strict";              ///< strict | warn: (39), (40) as errors or as warnings
  std::string timing = "continuous";          ///< continuous | sampled
  std::string state_source = "exact";         ///< exact | estimated | observer
  double velocity_filter_hz = 2000;           ///< Hz (not angular), > 0; state_source estimated only
  /// state_source observer (controllers/state_observer.hpp), sampled timing only:
  ObserverDesign observer_design = ObserverDesign::Kalman;  ///< kalman | luenberger (kObserverDesignNames)
  double observer_process_rms = 10e-9;       ///< m, >= 0: rms of the input disturbance (Kalman q = rms²)
  std::optional<double> observer_noise_rms;  ///< m, > 0: measurement noise (Kalman r = rms²); default the sensor's
  double observer_omega = 2 * std::numbers::pi * 1000;  ///< rad/s, > 0 (Luenberger)
  double observer_zeta = 0.7;                           ///< > 0 (Luenberger)
  NscSwitching switching = NscSwitching::LatchInward;   ///< nsc only: latch_inward | hysteresis (kNscSwitchingNames)
  double hysteresis = 0.01;                             ///< nsc only, switching hysteresis only, (0, 1)
};

/// Parameters of the `pid` and `pid_aw` controllers:
///   u = (kp + ki/s + kd s/(tf s + 1)) e,  e = r − y_meas.
struct PidSpec {
  double kp = 0;                             ///< 1 (m/m), >= 0
  double ki = 0;                             ///< 1/s, >= 0 (> 0 for pid_aw)
  double kd = 0;                             ///< s, >= 0
  double tf = 0;                             ///< s, >= 0, > 0 when kd > 0
  PidTiming timing = PidTiming::Continuous;  ///< continuous | sampled (kPidTimingNames)
  /// pid_aw only: back_calculation | conditional | clamping (kAntiWindupNames)
  AntiWindup anti_windup = AntiWindup::BackCalculation;
  double tt = 0;  ///< s, pid_aw back_calculation only, >= 0; 0 = automatic, see tracking_time()
};

/// The back-calculation tracking time constant T_t actually used: tt when tt > 0,
/// otherwise sqrt(kd/ki) = sqrt(T_i T_d) when kd > 0 (Åström's rule), kp/ki = T_i
/// when kd = 0 and kp > 0, and 1/ki for a pure integral controller. 0 when ki = 0.
inline double tracking_time(const PidSpec& p) {
  if (p.tt > 0) return p.tt;
  if (!(p.ki > 0)) return 0;
  if (p.kd > 0) return std::sqrt(p.kd / p.ki);
  if (p.kp > 0) return p.kp / p.ki;
  return 1.0 / p.ki;
}

/// The `open_loop` "controller": no feedback, a sine drives the plant directly,
///   command(t) = offset + amplitude · sin(2π f t − π/2)   (starts at its low point),
/// into the plant's command input (input: position, m; the inner loop of a
/// stage_chain plant, or any plant's ũ) or into the amplifier input of a stage_chain
/// (input: amplifier, V), bypassing the inner loop.
struct OpenLoopSpec {
  std::string input = "position";  ///< position | amplifier
  double offset = 0;               ///< m (position) or V (amplifier)
  double amplitude = 0;            ///< m or V, != 0
  double frequency = 1.0;          ///< Hz, > 0
};

/// Parameters of the `mpc` controller (controllers/mpc.hpp, MpcSpec). Its design
/// model and state source are the keys it shares with nsc and lq (NscSpec:
/// design_model, state_source, observer, velocity_filter); it is always sampled at
/// sampling.rate.
struct MpcKeys {
  int horizon = 20;                                 ///< samples, 1 … 200
  std::optional<Eigen::MatrixXd> Q;                 ///< n×n SPD, instead of q_bandwidth
  double q_bandwidth = 2 * std::numbers::pi * 300;  ///< rad/s, > 0: the default Q's ω_q
  double r = 1e-2;                                  ///< > 0, weight of the input deviation
  std::optional<double> rate_bound;                 ///< m/s, > 0: |u_k − u_{k−1}| ≤ rate_bound Ts
  std::string warm_start = "shifted";               ///< none | previous | shifted
  int max_qp_iterations = 0;                        ///< >= 0; 0: the solver's default
};

/// Parameters of the `time_optimal` "controller": the input of the time-optimal
/// bound (scenarios/bound.hpp) played back open loop through the plant.
struct TimeOptimalKeys {
  double tolerance = 1e-6;  ///< s, > 0: the bound's grid tolerance
};

struct ControllerSpec {
  std::string name;        ///< unique, [A-Za-z0-9_]+
  std::string type;        ///< a name of the controller registry: nsc | lq | pid | pid_aw | open_loop | added types
  NscSpec nsc;             ///< used by nsc and lq
  PidSpec pid;             ///< used by pid and pid_aw
  OpenLoopSpec open_loop;  ///< used by open_loop
  MpcKeys mpc;             ///< used by mpc (with nsc's design model and state source)
  PtosSpec ptos;           ///< used by ptos (likewise)
  CnfSpec cnf;             ///< used by cnf (likewise)
  TimeOptimalKeys time_optimal;  ///< used by time_optimal
  TypeParams params;             ///< the parameters of a type added at run time (scenarios/registry.hpp)
};

/// The reference of a case (models/reference.hpp, docs/scenario-format.md):
///   step       r = step from t = 0 (0 for a case of open_loop runs only);
///   staircase  r = levels[k] on [T_k, T_k + dwell_k), T_k = Σ_{j<k} dwell_j, held after;
///   triangle   a raster scan 0 → amplitude → 0, `lines` lines at line_rate (each
///              line a trace and a retrace of 1/(2 line_rate) each), 0 after;
///   sine       r = amplitude sin(2π frequency t) for `cycles` periods, 0 after.
struct CaseSpec {
  std::string name;            ///< default: default_case_name(step), e.g. step_500nm
  std::string type = "step";   ///< step | staircase | triangle | sine
  double step = 0;             ///< m, != 0 (type step)
  std::vector<double> levels;  ///< m, staircase: the stairs' levels
  std::vector<double> dwells;  ///< s, staircase: one per level (or dwell for all)
  double dwell = 0;            ///< s, staircase: the dwell of every stair (when dwells is empty)
  double amplitude = 0;        ///< m, triangle: the span 0 … amplitude; sine: the peak
  double line_rate = 0;        ///< Hz, triangle: lines per second (a line: trace + retrace)
  int lines = 1;               ///< triangle: number of lines
  double turnaround = 0.1;     ///< triangle: fraction of each trace/retrace left out at each end
  double frequency = 0;        ///< Hz, sine
  int cycles = 0;              ///< sine: periods of the reference
  int settle_cycles = 1;       ///< sine: periods left out before the error and the fit
};

/// The case types (CaseSpec::type).
inline constexpr std::array<std::string_view, 4> kCaseTypes{"step", "staircase", "triangle", "sine"};

/// The dwell of stair k of a staircase case (dwells[k], or dwell for all). A stair
/// with no entry in dwells (a scenario the checks refuse: one dwell per level) has 0.
inline double stair_dwell(const CaseSpec& k, std::size_t i) {
  if (k.dwells.empty()) return k.dwell;
  return i < k.dwells.size() ? k.dwells[i] : 0.0;
}

/// How long the reference of a case runs, s: 0 for a step (held for ever), the sum of
/// the dwells, lines / line_rate, cycles / frequency.
inline double case_reference_length(const CaseSpec& k) {
  if (k.type == "staircase") {
    double t = 0;
    for (std::size_t i = 0; i < k.levels.size(); ++i) t += stair_dwell(k, i);
    return t;
  }
  if (k.type == "triangle") return k.line_rate > 0 ? k.lines / k.line_rate : 0.0;
  if (k.type == "sine") return k.frequency > 0 ? k.cycles / k.frequency : 0.0;
  return 0.0;
}

/// The largest |r| of a case, m, and (staircase) the largest |jump| between levels
/// (from 0 to the first): the set point the nsc/lq design is made for on a case
/// that is not a step (docs/controllers.md).
inline double case_design_level(const CaseSpec& k) {
  if (k.type == "staircase") {
    double m = 0, prev = 0;
    for (const double v : k.levels) {
      m = std::max({m, std::abs(v), std::abs(v - prev)});
      prev = v;
    }
    return m;
  }
  if (k.type == "triangle" || k.type == "sine") return std::abs(k.amplitude);
  return k.step;
}

/// The least and largest r of a case, m.
inline std::pair<double, double> case_reference_range(const CaseSpec& k) {
  if (k.type == "staircase") {
    double lo = 0, hi = 0;
    for (const double v : k.levels) lo = std::min(lo, v), hi = std::max(hi, v);
    return {lo, hi};
  }
  if (k.type == "triangle") return {std::min(0.0, k.amplitude), std::max(0.0, k.amplitude)};
  if (k.type == "sine") return {-std::abs(k.amplitude), std::abs(k.amplitude)};
  return {std::min(0.0, k.step), std::max(0.0, k.step)};
}

/// "step_<N>nm" with N the step in nanometres, shortest form (step_500nm,
/// step_10000nm, step_-500nm, step_0.5nm).
inline std::string default_case_name(double step) {
  const double nm = std::round(step * 1e9 * 1e6) / 1e6;
  return "step_" + format_number(nm) + "nm";
}

/// What to do when a guard fires more than max_events times within `window`.
struct ChatterSpec {
  int max_events = 100;                         ///< >= 1
  double window = 1e-6;                         ///< s, > 0
  ChatterPolicy policy = ChatterPolicy::Error;  ///< error | latch (kChatterPolicyNames)
};

struct SolverSpec {
  SolverMethod type = SolverMethod::cvode;  ///< cvode | odeint | exact (kSolverMethodNames)
  double rtol = 1e-9;                       ///< [1e-14, 1e-2]
  double atol_scale = 1e-9;                 ///< (0, 1]: atol of each state = atol_scale × its typical magnitude
  double max_step = 0;                      ///< s, >= 0 (0: no limit)
  long max_steps = 1000000;                 ///< >= 1
  ChatterSpec chatter;
};

struct OutputSpec {
  std::string file;     ///< default results/<scenario name>.h5
  double grid = 10e-6;  ///< s, > 0, <= duration
};

/// What `pztsim bode` computes: the plant from its command input (m) to the measured
/// position (a stage_chain: the sensor's analog output y_analog), linearised at rest
/// on `points` log-spaced frequencies over [f_min, f_max], and a simulated sine sweep
/// of the nonlinear plant on sweep_points frequencies over [f_min, sweep_f_max].
struct BodeSpec {
  double f_min = 1.0, f_max = 5000.0;  ///< Hz, 0 < f_min < f_max
  int points = 200;                    ///< >= 2
  bool sweep = true;
  int sweep_points = 25;        ///< >= 1
  double sweep_f_max = 2000.0;  ///< Hz, f_min <= sweep_f_max <= f_max
  double amplitude = 100e-9;    ///< m, > 0: sine amplitude of the sweep
  int settle_periods = 3;       ///< >= 1
  double settle_time = 20e-3;   ///< s, >= 0: settle at least this long
  int measure_periods = 3;      ///< >= 1
  int samples_per_period = 64;  ///< >= 8
  /// A reference response drawn and compared beside the plant's: none, or the
  /// paper's plant (1) with tau0 = 0.8 ms, tau1 = 32 us (Fig. 2).
  std::string reference = "none";  ///< none | plant1
};

/// One perturbed parameter of a Monte Carlo study (montecarlo.parameters[i]), by its
/// path in the syntax of --set (params.hpp), resolved on the loaded scenario with its
/// defaults. The arguments of its distribution are texts, each a quantity in the unit
/// of the key at `path` ("5 nm", "-1.2e6 1/s^2"), or a percentage of the key's
/// nominal value: for sigma a relative width ("3 %": sigma = 0.03 |nominal|), for
/// mean, median, low, mode, high and values an offset from it ("-5 %": 0.95 nominal).
/// scenarios/study.hpp resolves them when the scenario loads. Empty: not given.
///   normal            mean (default: nominal), sigma
///   uniform           low, high
///   lognormal         median (default: nominal), sigma_log: X = median exp(sigma_log Z)
///   truncated_normal  mean (default: nominal), sigma, low, high
///   triangular        low, mode (default: nominal), high
///   discrete          values, weights (default: equal)
/// A parameter of a grid study (method: grid) has `levels` instead: the values the
/// full factorial takes for it.
struct StudyParameterSpec {
  std::string path;
  std::vector<std::string> also;  ///< keys set to the same value (a tied parameter)
  std::vector<std::string> levels;
  std::string distribution = "normal";
  std::string mean, sigma, low, high, mode, median;
  double sigma_log = 0;
  std::vector<std::string> values;
  std::vector<double> weights;
};

/// The metrics a specification can bound: the columns of a study's table.
/// rms_error and peak_error are those of the segments of a case beyond a step (a
/// stair, a line, a sine); gain and phase_deg a sine's.
inline constexpr std::array<std::string_view, 10> kStudyMetrics{
    "settling_time_s", "overshoot", "iae",        "peak_abs_u", "saturated_time_s",
    "switches",        "rms_error", "peak_error", "gain",       "phase_deg"};

/// A named specification of a study (montecarlo.specs[i]), tested per run: the
/// metric at most `max` or at least `min` (texts in the metric's unit; overshoot also
/// as a percentage, "5 %"). A run that did not settle, or failed, fails every spec.
struct StudySpecSpec {
  std::string name;
  std::string metric = "settling_time_s";
  std::string max, min;
};

/// The `montecarlo:` section. A scenario is a study when it lists parameters.
struct MonteCarloSpec {
  std::string method = "random";   ///< random | lhs | sobol | grid | saltelli
  long samples = 1000;             ///< >= 1; not for grid; saltelli: N base points (N (k + 2) samples)
  std::uint64_t seed = 0;          ///< keys the draws and the sensor noise of every sample
  std::string design = "nominal";  ///< nominal | per_sample
  std::vector<StudyParameterSpec> parameters;
  std::vector<StudySpecSpec> specs;
  double stop_width = 0;      ///< key stop.width: 0 (no early stop) or in (0, 1)
  long traces_first = 0;      ///< key traces.first: full traces of the first K samples
  long traces_worst = 0;      ///< key traces.worst: full traces of the K worst samples per controller
  double position_limit = 0;  ///< m, >= 0: a run whose |y| exceeds it fails as unstable; 0: none
};

/// One free parameter of `pztsim tune` (tune.parameters[i]): a key of the tuned
/// controller (kp, omega) and its box, quantities in the key's unit. scale: log
/// searches log(x) (low > 0), linear x; auto is log when low > 0 and high/low ≥ 10.
struct TuneParameterSpec {
  std::string key;
  std::string low, high;
  std::string scale = "auto";  ///< auto | log | linear
};

/// The `tune:` section: what `pztsim tune` minimises, under which constraints, with
/// which search (scenarios/tune.hpp).
struct TuneSpec {
  std::string controller;                     ///< the controller's name (--controller overrides)
  std::string objective = "total";            ///< total | mean | worst | iae | p95
  std::vector<TuneParameterSpec> parameters;  ///< empty: the type's free parameters in their default box
  bool no_saturation = false;                 ///< constraints.no_saturation
  std::string overshoot;                      ///< constraints.overshoot: the largest overshoot ("5 %"); "" none
  bool stable = true;                         ///< constraints.stable: the loop on the linearised plant
  std::string command_rate;                   ///< constraints.command_rate: the largest peak command rate; "" none
  std::string global = "crs";                 ///< search.global: crs | direct | none
  std::string local = "sbplx";                ///< search.local: sbplx | neldermead | cobyla | none
  long evaluations = 6000;                    ///< search.evaluations: the global search's budget
  long local_evaluations = 1500;              ///< search.local_evaluations
  std::uint64_t seed = 0;                     ///< search.seed (crs draws)
  long samples = 64;                          ///< objective p95: Monte Carlo samples per evaluation
};

struct Scenario {
  std::string name;         ///< required, [A-Za-z0-9_-]+
  std::string description;  ///< optional
  PlantSpec plant;
  std::vector<ControllerSpec> controllers;  ///< >= 1
  std::vector<CaseSpec> cases;              ///< >= 1
  double duration = 10e-3;                  ///< s, > 0
  double sample_rate = 20e3;                ///< key sampling.rate, Hz, > 0 (used by timing: sampled)
  SolverSpec solver;
  OutputSpec output;
  double settle_band = 30e-9;   ///< key metrics.settle_band, m, > 0
  std::string settle_on = "y";  ///< key metrics.settle_on: y | y_meas (the position settling is judged on)
  std::string baseline;         ///< key comparison.baseline; default: the first controller
  bool bound = false;           ///< key comparison.bound: pztsim run adds the time-optimal bound's run
  std::uint64_t seed = 0;
  BodeSpec bode;              ///< key bode: used by `pztsim bode` only
  MonteCarloSpec montecarlo;  ///< key montecarlo: used by `pztsim montecarlo` only
  TuneSpec tune;              ///< key tune: used by `pztsim tune` only
  // filled by the loader:
  std::string source_file;  ///< the path as given (not a YAML key)
  // set by a Monte Carlo study (not a YAML key):
  std::uint64_t noise_sample = 0;  ///< the sample whose sensor noise a run draws: (seed, sample, block)
};

// ---------------------------------------------------------------------------------
// The registry's part in the schema (scenarios/registry.hpp, registry.cpp)
// ---------------------------------------------------------------------------------

/// The values of plant.type and controllers[].type, in the order their messages list
/// them, and the meaning of the key (built from each row's summary).
Choices plant_type_choices();
const std::string& plant_type_doc();
Choices controller_type_choices();
const std::string& controller_type_doc();
/// The keys of the plant's type (its row's schema); none for an unknown type.
void declare_plant_keys(KeyVisitor& v, PlantSpec& p);
/// The keys of the controller's type (its row's schema); none for an unknown type.
void declare_controller_keys(KeyVisitor& v, ControllerSpec& c);
/// The rules of controller i's type that involve the rest of the scenario.
void declare_controller_rules(KeyVisitor& v, const Scenario& s, const ControllerSpec& c, std::size_t i);
/// False for a type driven by its own signal, whose cases have no step (open_loop);
/// true otherwise, also for an unknown type.
bool controller_needs_step(std::string_view type);
/// True when controllers of the type follow references of case type `case_type`
/// (ControllerType::case_types; every type follows steps).
bool controller_follows(std::string_view type, std::string_view case_type);
/// The case types a controller type follows, as "step, staircase, …".
std::string controller_case_types(std::string_view type);

// ---------------------------------------------------------------------------------
// The visit functions
// ---------------------------------------------------------------------------------

namespace detail {

inline std::string shape_text(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

/// Shape rules of (A, B, C[, D]): A n×n, B n×1, C 1×n, D 1×1 (B, C, D: the shapes
/// are read against A; A itself is square by its Shape).
template <class V>
void check_state_space_shapes(V& v, const std::optional<Eigen::MatrixXd>& A, const std::optional<Eigen::MatrixXd>& B,
                              const std::optional<Eigen::MatrixXd>& C, const std::optional<Eigen::MatrixXd>* D) {
  if (A && B)
    v.check(B->rows() == A->rows() && B->cols() == 1, "B", [&] {
      return "is " + shape_text(*B) + " but A is " + shape_text(*A) + ": B must be " + std::to_string(A->rows()) + "x1";
    });
  if (A && C)
    v.check(C->cols() == A->cols() && C->rows() == 1, "C", [&] {
      return "is " + shape_text(*C) + " but A is " + shape_text(*A) + ": C must be 1x" + std::to_string(A->cols());
    });
  if (D && *D)
    v.check((*D)->rows() == 1 && (*D)->cols() == 1, "D", [&] { return "is " + shape_text(**D) + ": D must be 1x1"; });
}

/// state_names and state_units of an n-state model (a state_space plant, a general
/// design model): each list empty (not declared) or of n entries.
template <class V>
void visit_state_labels(V& v, std::vector<std::string>& names, std::vector<std::string>& units, Eigen::Index n) {
  v.texts("state_names", names, Charset::identifier, "name of each state, in order (n entries); default x1 ... xn");
  v.texts("state_units", units, Charset::nonempty,
          "unit of each state, in order (n entries), e.g. [m, m/s, A]; default unknown");
  for (const auto& [key, list] : {std::pair{"state_names", &names}, std::pair{"state_units", &units}})
    if (n > 0)
      v.check(list->empty() || static_cast<Eigen::Index>(list->size()) == n, key, [&, list = list] {
        return "has " + std::to_string(list->size()) + " entries but the model has " + std::to_string(n) +
               " states: give one per state, or leave it out";
      });
}

/// A derived value for messages, to 6 significant digits.
inline std::string g6(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

inline std::string hz_text(double omega) {
  return g6(omega) + " rad/s = " + g6(omega / (2 * std::numbers::pi)) + " Hz";
}

}  // namespace detail

/// a1, a2, b_tilde of the companion form (35).
template <class V>
void visit_companion(V& v, DesignModelSpec& s) {
  v.number("a1", s.a1, Unit::InverseTimeSquared, Constraint::any(),
           "a1 of A = [0 1; a1 a2] in (35); (39) and (40) use it");
  v.number("a2", s.a2, Unit::InverseTime, Constraint::any(), "a2 of A = [0 1; a1 a2] in (35)");
  v.number("b_tilde", s.b_tilde, Unit::InverseTimeSquared, Constraint::positive(),
           "input gain b~ of (35) in positive-gain form x' = A x + [0; b~] sat(u)");
}

/// The design model section: a general (A, B, C), or else a1, a2, b_tilde.
template <class V>
void visit(V& v, DesignModelSpec& s) {
  v.choice("fit", s.fit, {"none", "plant"},
           "none: the model written here (default (35)); plant: a 2nd-order fit to the plant, DC gain matched");
  if (s.fit == "plant") {
    v.number("fit_f_min", s.fit_f_min, Unit::Frequency, Constraint::positive(), "lowest fitted frequency (Hz)");
    v.number("fit_f_max", s.fit_f_max, Unit::Frequency, Constraint::positive(), "highest fitted frequency (Hz)");
    v.check_pair(
        s.fit_f_min < s.fit_f_max, "fit_f_max",
        [&] {
          return "= " + format_number(s.fit_f_max) +
                 " Hz violates fit_f_max > fit_f_min = " + format_number(s.fit_f_min) + " Hz";
        },
        "fit_f_min",
        [&] {
          return "= " + format_number(s.fit_f_min) +
                 " Hz violates fit_f_min < fit_f_max = " + format_number(s.fit_f_max) + " Hz";
        });
    for (const char* k : {"A", "B", "C", "a1", "a2", "b_tilde"})
      v.excluded(k, "fit: plant computes the design model from the plant");
    return;
  }
  for (const char* k : {"fit_f_min", "fit_f_max"}) v.excluded(k, "it applies only with fit: plant");
  v.matrix("A", s.A, Shape::square, "general design model: A (n x n); A, B, C replace a1, a2, b_tilde");
  v.matrix("B", s.B, Shape::column, "general design model: B (n x 1), positive-gain form");
  v.matrix("C", s.C, Shape::row, "general design model: C (1 x n)");
  if (s.A || s.B || s.C) {
    for (const char* k : {"a1", "a2", "b_tilde"}) v.excluded(k, "A, B, C are given and replace a1, a2, b_tilde");
    for (const auto& [key, m] : {std::pair{"A", &s.A}, std::pair{"B", &s.B}, std::pair{"C", &s.C}})
      v.check(m->has_value(), key, [] { return "is missing: a general design model needs all of A, B and C"; });
    detail::check_state_space_shapes(v, s.A, s.B, s.C, nullptr);
    detail::visit_state_labels(v, s.state_names, s.state_units, s.A ? s.A->rows() : 0);
  } else {
    for (const char* k : {"state_names", "state_units"})
      v.excluded(k, "the companion form's states are [position (m), velocity (m/s)]; they apply to A, B, C");
    visit_companion(v, s);
  }
}

/// The order n of a design model (2 for the companion form).
inline Eigen::Index design_order(const DesignModelSpec& s) { return s.A ? s.A->rows() : 2; }

template <class V>
void visit(V& v, FlexureMode& m) {
  v.number("frequency", m.frequency_hz, Unit::Frequency, Constraint::positive(), "undamped natural frequency (Hz)",
           Need::required);
  v.number("damping", m.damping, Unit::Dimensionless, Constraint::positive(), "damping ratio zeta", Need::required);
  v.number("gain", m.gain, Unit::Dimensionless, Constraint::any(), "share g of the DC gain", Need::required);
}

template <class V>
void visit(V& v, StageChainSpec& c) {
  v.number("rest", c.rest, Unit::Voltage, Constraint::any(),
           "PZT voltage at rest (the amplifier's DC offset); commands, steps and the position are relative to the "
           "rest position");
  v.section(
      "amplifier",
      [&] {
        auto& a = c.amplifier;
        v.number("gain", a.gain, Unit::Dimensionless, Constraint::positive(), "voltage gain (V/V)");
        v.optional_number("output_resistance", a.r_out, Unit::Resistance, Constraint::positive(),
                          "output resistance R_out; sets the bandwidth 1/(2 pi R_out C_p) instead of bandwidth");
        if (a.r_out)
          v.excluded("bandwidth", "output_resistance is given and sets the bandwidth 1/(2 pi R_out C_p)");
        else
          v.number("bandwidth", a.f_bw, Unit::Frequency, Constraint::positive(),
                   "first-order small-signal bandwidth (Hz)");
        v.number("current_limit", a.i_max, Unit::Current, Constraint::positive(),
                 "output current limit I_max (the average current when peak_current is given)");
        v.optional_number("peak_current", a.i_peak, Unit::Current, Constraint::positive(),
                          "peak output current I_pk > current_limit, for peak_duration from a full budget; default "
                          "none (one limit, current_limit)");
        if (a.i_peak) {
          v.number("peak_duration", a.t_peak, Unit::Time, Constraint::positive(),
                   "how long peak_current lasts from a full budget (I^2 t budget)");
          v.check(*a.i_peak > a.i_max, "peak_current", [&] {
            return "= " + format_number(*a.i_peak) +
                   " A violates peak_current > current_limit = " + format_number(a.i_max) + " A";
          });
        } else {
          v.excluded("peak_duration", "it applies only with peak_current");
        }
        v.number("capacitance", a.c_p, Unit::Capacitance, Constraint::positive(),
                 "PZT capacitance C_p; slew limit I_max / C_p");
        v.number("v_min", a.v_min, Unit::Voltage, Constraint::any(), "lower output limit");
        v.number("v_max", a.v_max, Unit::Voltage, Constraint::any(), "upper output limit");
        v.check_pair(
            a.v_min < a.v_max, "v_max",
            [&] {
              return "= " + format_number(a.v_max) + " V violates v_max > v_min = " + format_number(a.v_min) + " V";
            },
            "v_min",
            [&] {
              return "= " + format_number(a.v_min) + " V violates v_min < v_max = " + format_number(a.v_max) + " V";
            });
      },
      "the PZT drive amplifier");
  v.check(c.rest >= c.amplifier.v_min && c.rest <= c.amplifier.v_max, "rest", [&] {
    return "= " + format_number(c.rest) + " V violates amplifier.v_min <= rest <= amplifier.v_max (" +
           format_number(c.amplifier.v_min) + " V ... " + format_number(c.amplifier.v_max) + " V)";
  });
  v.section(
      "pzt",
      [&] {
        auto& z = c.pzt;
        v.choice("model", c.pzt_model, {"bouc_wen", "prandtl_ishlinskii"},
                 "the hysteresis model: bouc_wen, or prandtl_ishlinskii (play operators; by default fitted to the "
                 "Bouc-Wen keys below over the amplifier's range)");
        v.number("d", z.d, Unit::LengthPerVoltage, Constraint::positive(), "piezoelectric gain (stroke per volt)");
        v.number("alpha", z.alpha, Unit::Dimensionless, Constraint::positive(), "Bouc-Wen hysteresis gain alpha");
        v.number("beta", z.beta, Unit::InverseVoltage, Constraint::any(), "Bouc-Wen loop shape beta (1/V for n = 1)");
        v.number("gamma", z.gamma, Unit::InverseVoltage, Constraint::any(),
                 "Bouc-Wen loop shape gamma (1/V for n = 1)");
        v.number("n", z.n, Unit::Dimensionless, Constraint::at_least(1), "Bouc-Wen smoothness exponent");
        const bool pi = c.pzt_model == "prandtl_ishlinskii";
        if (pi)
          v.excluded("h0", "model prandtl_ishlinskii starts from its play state after plant.preload");
        else
          v.optional_number("h0", c.h0, Unit::Length, Constraint::any(),
                            "hysteretic state h at rest and t = 0; default the end of plant.preload (the virgin "
                            "curve from 0 V to rest)");
        auto& q = c.pi;
        if (pi) {
          v.numbers("thresholds", q.thresholds, Unit::Voltage, Constraint::positive(),
                    "play thresholds r_i, increasing (with weights and w0); default fitted to the Bouc-Wen keys");
          if (q.thresholds.empty()) {
            v.integer("operators", q.operators, Constraint::closed(1, 64),
                      "number of play operators of the fit to the Bouc-Wen keys");
            v.excluded("weights", "it applies only with thresholds (else the weights are fitted)");
            v.excluded("w0", "it applies only with thresholds (else the weights are fitted)");
          } else {
            v.excluded("operators", "thresholds are given: nothing is fitted");
            v.numbers("weights", q.weights, Unit::Dimensionless, Constraint::non_negative(),
                      "play weights w_i, one per threshold");
            v.number("w0", q.w0, Unit::Dimensionless, Constraint::positive(), "weight of the linear term",
                     Need::required);
            for (std::size_t i = 1; i < q.thresholds.size(); ++i)
              v.check(q.thresholds[i] > q.thresholds[i - 1], "thresholds[" + std::to_string(i) + "]", [&, i] {
                return "= " + format_number(q.thresholds[i]) + " V violates thresholds[" + std::to_string(i) +
                       "] > thresholds[" + std::to_string(i - 1) + "] = " + format_number(q.thresholds[i - 1]) +
                       " V (increasing)";
              });
            v.check(q.weights.size() == q.thresholds.size(), "weights", [&] {
              return "has " + std::to_string(q.weights.size()) + " entries, violates one weight per threshold (" +
                     std::to_string(q.thresholds.size()) + " thresholds)";
            });
          }
          v.number("rate_gain", q.rate_gain, Unit::Time, Constraint::non_negative(),
                   "rate-dependent thresholds r_i + rate_gain q, q the filtered |dV/dt| (0: rate independent)");
          v.number("rate_tau", q.rate_tau, Unit::Time, Constraint::positive(),
                   "time constant of the filter of |dV/dt| for the thresholds");
        } else {
          for (const char* k : {"thresholds", "operators", "weights", "w0", "rate_gain", "rate_tau"})
            v.excluded(k, "it applies only with model: prandtl_ishlinskii");
        }
        v.check_pair(
            z.beta + z.gamma > 0, "beta",
            [&] {
              return "= " + format_number(z.beta) +
                     " 1/V violates beta + gamma > 0 (gamma = " + format_number(z.gamma) + " 1/V)";
            },
            "gamma",
            [&] {
              return "= " + format_number(z.gamma) + " 1/V violates beta + gamma > 0 (beta = " + format_number(z.beta) +
                     " 1/V)";
            });
        v.check_pair(
            z.beta >= std::abs(z.gamma), "beta",
            [&] {
              return "= " + format_number(z.beta) +
                     " 1/V violates beta >= |gamma| = " + format_number(std::abs(z.gamma)) +
                     " 1/V (a bounded, passive loop)";
            },
            "gamma",
            [&] {
              return "= " + format_number(z.gamma) + " 1/V violates |gamma| <= beta = " + format_number(z.beta) +
                     " 1/V (a bounded, passive loop)";
            });
      },
      "the PZT actuator: Bouc-Wen hysteresis x_p = d V - h");
  v.section(
      "creep",
      [&] {
        auto& k = c.creep;
        v.boolean("enabled", k.enabled, "add the creep operator between the PZT and the flexure");
        v.number("rate_per_decade", k.rate_per_decade, Unit::Dimensionless, Constraint::positive(),
                 "creep per decade of time (0.015 = 1.5 %)");
        v.number("t_min", k.t_min, Unit::Time, Constraint::positive(), "start of the fitted time span");
        v.number("t_max", k.t_max, Unit::Time, Constraint::positive(), "end of the fitted time span");
        v.integer("per_decade", k.per_decade, Constraint::at_least(1), "Kelvin-Voigt elements per decade");
        v.check_pair(
            k.t_min < k.t_max, "t_max",
            [&] {
              return "= " + format_number(k.t_max) + " s violates t_max > t_min = " + format_number(k.t_min) + " s";
            },
            "t_min",
            [&] {
              return "= " + format_number(k.t_min) + " s violates t_min < t_max = " + format_number(k.t_max) + " s";
            });
      },
      "optional linear creep (Kelvin-Voigt elements fitted to the log law)");
  v.section(
      "flexure",
      [&] {
        v.list("modes", c.flexure.modes, ListRule{1, nullptr}, "resonance modes {frequency, damping, gain} (>= 1)");
      },
      "the flexure mechanics: a modal sum");
  v.section(
      "sensor",
      [&] {
        auto& n = c.sensor;
        v.number("bandwidth", n.f_s, Unit::Frequency, Constraint::positive(), "first-order sensor bandwidth (Hz)");
        v.number("noise", n.sigma, Unit::Length, Constraint::non_negative(),
                 "white noise standard deviation per ADC sample");
        v.integer("adc_bits", n.bits, Constraint::closed(1, 32), "ADC resolution");
        v.number("adc_min", n.range_min, Unit::Length, Constraint::any(), "ADC range, lower end");
        v.number("adc_max", n.range_max, Unit::Length, Constraint::any(), "ADC range, upper end");
        v.check_pair(
            n.range_min < n.range_max, "adc_max",
            [&] {
              return "= " + format_number(n.range_max) +
                     " m violates adc_max > adc_min = " + format_number(n.range_min) + " m";
            },
            "adc_min",
            [&] {
              return "= " + format_number(n.range_min) +
                     " m violates adc_min < adc_max = " + format_number(n.range_max) + " m";
            });
        v.integer("delay_samples", n.delay_samples, Constraint::closed(0, 64), "transport delay in whole ADC samples");
        auto& a = c.sensor_noise;
        v.optional_number("analog_noise", a.rms, Unit::Length, Constraint::non_negative(),
                          "RMS of white noise at the analog output y_analog (in the sensor bandwidth), fed back by "
                          "the analog inner loop; added to noise at the ADC (default none)");
        v.optional_number("drift_rate", a.drift_rate, Unit::Velocity, Constraint::any(),
                          "thermal drift rate of the sensor output (default none)");
        v.optional_number("drift_walk", a.drift_walk, Unit::Length, Constraint::non_negative(),
                          "random-walk drift: its RMS after 1 s (m/sqrt(s)); default none");
        if (a.rms) {
          v.optional_number("flicker_corner", a.flicker_corner, Unit::Frequency, Constraint::positive(),
                            "1/f noise corner: the flicker density equals analog_noise's white density there "
                            "(default none)");
        } else {
          v.excluded("flicker_corner", "it applies only with analog_noise");
        }
        if (a.flicker_corner) {
          v.number("flicker_min", a.flicker_min, Unit::Frequency, Constraint::positive(),
                   "lowest corner of the 1/f synthesis (the 1/f band starts at about 3 flicker_min)");
          v.check(a.flicker_min < n.f_s, "flicker_min", [&] {
            return "= " + format_number(a.flicker_min) +
                   " Hz violates flicker_min < bandwidth = " + format_number(n.f_s) + " Hz";
          });
        } else {
          v.excluded("flicker_min", "it applies only with flicker_corner");
        }
        if (a.enabled()) {
          v.optional_number("noise_rate", a.rate, Unit::Frequency, Constraint::positive(),
                            "rate of the piecewise-constant analog noise steps; default 10 x sampling.rate");
          v.check(!a.rate || *a.rate >= 10 * n.f_s, "noise_rate", [&] {
            return "= " + format_number(*a.rate) +
                   " Hz violates noise_rate >= 10 bandwidth = " + format_number(10 * n.f_s) +
                   " Hz (well above the sensor bandwidth)";
          });
        } else {
          v.excluded("noise_rate", "it applies only with analog_noise, drift_rate or drift_walk");
        }
      },
      "the capacitive sensor and its ADC (sampled at sampling.rate)");
  v.section(
      "dac",
      [&] {
        auto& d = c.dac;
        v.integer("bits", d.bits, Constraint::closed(1, 32), "DAC resolution");
        v.number("min", d.min, Unit::Length, Constraint::any(), "DAC range (position command), lower end");
        v.number("max", d.max, Unit::Length, Constraint::any(), "DAC range, upper end");
        v.check_pair(
            d.min < d.max, "max",
            [&] { return "= " + format_number(d.max) + " m violates max > min = " + format_number(d.min) + " m"; },
            "min",
            [&] { return "= " + format_number(d.min) + " m violates min < max = " + format_number(d.max) + " m"; });
        v.integer("delay_samples", d.delay_samples, Constraint::closed(0, 64), "computation delay in whole samples");
      },
      "the DSP's DAC from the outer controller to the inner loop (at sampling.rate)");
  v.section(
      "inner_loop",
      [&] {
        auto& l = c.inner_loop;
        v.choice("type", l.type, {"integral_notch", "integral_irc", "none"},
                 "integral_notch (integral + lag + notch), integral_irc (integral + lag around IRC damping), "
                 "or none (u = r / k_p_hat, open loop)");
        v.choice("feedforward", l.feedforward, {"none", "inverse_bouc_wen", "inverse_prandtl_ishlinskii"},
                 "inverse_bouc_wen: a copy of the pzt's Bouc-Wen model cancels the hysteresis at the amplifier input; "
                 "inverse_prandtl_ishlinskii: the closed-form inverse of the pzt's PI operator (rate independent)");
        v.optional_number("k_p_hat", l.k_p_hat, Unit::LengthPerVoltage, Constraint::positive(),
                          "assumed stage gain per volt at the amplifier input; default gain * d * (1 - alpha), "
                          "gain * d w0 for model prandtl_ishlinskii, gain * d with a feedforward, times "
                          "D_f/(D_f - 1) with integral_irc");
        if (l.type == "integral_irc") {
          v.number("k_i", l.pre.k_i, Unit::InverseTime, Constraint::positive(), "integral gain");
          v.number("tau_a", l.pre.tau_a, Unit::Time, Constraint::positive(), "lag time constant");
          v.number("irc_d_f", l.irc_d_f, Unit::Dimensionless, Constraint::open(1, 1e6),
                   "IRC feedthrough factor D_f (> 1); the gain follows the maximum-damping rule for mode 1");
          v.excluded("notch", "type integral_irc damps the flexure by IRC, not by a notch");
        } else if (l.type == "integral_notch") {
          v.number("k_i", l.pre.k_i, Unit::InverseTime, Constraint::positive(), "integral gain");
          v.number("tau_a", l.pre.tau_a, Unit::Time, Constraint::positive(), "lag time constant");
          v.section(
              "notch",
              [&] {
                v.boolean("enabled", l.pre.notch, "false: no notch, N(s) = 1");
                v.number("omega_zero", l.pre.omega_n, Unit::AngularFrequency, Constraint::positive(),
                         "frequency of the notch zeros (flexure mode 1)");
                v.number("zeta_zero", l.pre.zeta_z, Unit::Dimensionless, Constraint::non_negative(),
                         "damping of the zeros");
                v.number("omega_pole", l.pre.omega_p, Unit::AngularFrequency, Constraint::positive(),
                         "frequency of the notch poles (= omega_zero: classic notch)");
                v.number("zeta_pole", l.pre.zeta_p, Unit::Dimensionless, Constraint::positive(),
                         "damping of the poles");
              },
              "N(s) = (s^2/wz^2 + 2 zz s/wz + 1) / (s^2/wp^2 + 2 zp s/wp + 1)");
        } else {
          for (const char* k : {"k_i", "tau_a"})
            v.excluded(k, "it applies only with type: integral_notch or integral_irc");
          v.excluded("notch", "it applies only with type: integral_notch");
        }
        if (l.type != "integral_irc") v.excluded("irc_d_f", "it applies only with type: integral_irc");
      },
      "the analog inner loop around the chain");
  const bool ff = c.inner_loop.feedforward != "none";
  v.check(c.inner_loop.k_p_hat.has_value() || ff || c.pzt_model != "bouc_wen" || c.pzt.alpha < 1, "pzt.alpha", [&] {
    return "= " + format_number(c.pzt.alpha) +
           " violates alpha < 1 when inner_loop.k_p_hat is not given: the default k_p_hat = gain d (1 - alpha) "
           "(the Bouc-Wen small-signal slope) must be > 0; give inner_loop.k_p_hat, or use "
           "inner_loop.feedforward: inverse_bouc_wen";
  });
  v.section(
      "preload",
      [&] {
        auto& p = c.preload;
        v.choice("type", p.type, {"demagnetised", "none", "sine", "path"},
                 "the PZT's voltage history before t = 0, from 0 V (virgin) to rest: demagnetised (h0 = 0, the limit "
                 "of decaying cycles about rest), none (straight to rest), sine (conditioning cycles about rest) or "
                 "path (turning points)");
        if (p.type == "sine") {
          v.number("amplitude", p.amplitude, Unit::Voltage, Constraint::positive(),
                   "amplitude of the cycles about rest", Need::required);
          v.integer("cycles", p.cycles, Constraint::closed(1, 1000), "number of cycles");
          v.boolean("decay", p.decay, "amplitudes falling linearly to amplitude/cycles (a demagnetising cycle)");
          v.check(c.rest + p.amplitude <= c.amplifier.v_max && c.rest - p.amplitude >= c.amplifier.v_min, "amplitude",
                  [&] {
                    return "= " + format_number(p.amplitude) +
                           " V violates amplifier.v_min <= rest +- amplitude <= amplifier.v_max (rest = " +
                           format_number(c.rest) + " V, " + format_number(c.amplifier.v_min) + " V ... " +
                           format_number(c.amplifier.v_max) + " V)";
                  });
        } else {
          for (const char* k : {"amplitude", "cycles", "decay"}) v.excluded(k, "it applies only with type: sine");
        }
        if (p.type == "path") {
          v.numbers("voltages", p.voltages, Unit::Voltage, Constraint::any(),
                    "the turning points after 0 V and before rest");
          for (std::size_t i = 0; i < p.voltages.size(); ++i)
            v.check(p.voltages[i] >= c.amplifier.v_min && p.voltages[i] <= c.amplifier.v_max,
                    "voltages[" + std::to_string(i) + "]", [&, i] {
                      return "= " + format_number(p.voltages[i]) +
                             " V violates amplifier.v_min <= voltage <= amplifier.v_max (" +
                             format_number(c.amplifier.v_min) + " V ... " + format_number(c.amplifier.v_max) + " V)";
                    });
          v.check(!p.voltages.empty(), "voltages", [] { return "is empty: a path needs turning points"; });
        } else {
          v.excluded("voltages", "it applies only with type: path");
        }
      },
      "the history before t = 0 that sets the hysteretic state at rest");
  v.check(!(c.h0 && (c.preload.type == "sine" || c.preload.type == "path")), "pzt.h0", [&] {
    return "= " + format_number(*c.h0) + " m and preload.type = " + c.preload.type +
           " both set the hysteretic state at rest: give one";
  });
  if (c.h0) {
    const bool shape_ok = c.pzt.d > 0 && c.pzt.alpha > 0 && c.pzt.beta + c.pzt.gamma > 0 && c.pzt.n >= 1;
    const double hb = shape_ok ? BoucWenPzt::h_bound(c.pzt) : 0.0;
    v.check(!shape_ok || std::abs(*c.h0) <= hb, "pzt.h0", [&] {
      return "= " + format_number(*c.h0) + " m violates |h0| <= (alpha d/(beta + gamma))^(1/n) = " + format_number(hb) +
             " m (the bound of the Bouc-Wen state)";
    });
  }
}

/// The hysteretic state at rest: pzt.h0, or 0 for a demagnetised stage, or the end of
/// the preload history from 0 V on the virgin curve to rest.
inline double rest_h0(const StageChainSpec& c) {
  if (c.h0) return *c.h0;
  if (c.preload.type == "demagnetised") return 0.0;
  const std::vector<double> path = preload_path(c.preload, c.rest);
  double h = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) h = bouc_wen_h_after(c.pzt, h, path[i], path[i + 1]);
  return h;
}

/// The PI operator of a stage with model prandtl_ishlinskii: the given thresholds,
/// weights and w0, or the fit (models/prandtl_ishlinskii_fit.hpp, `operators`
/// thresholds) to the scenario's Bouc-Wen pzt over the amplifier's range
/// [v_min, v_max]. The fit is memoised per (Bouc-Wen parameters, range, operators).
PrandtlIshlinskiiOperator pi_operator(const StageChainSpec& c);

/// The PI PZT at rest: d, the operator, the rate-dependent option, v0 = rest and z0 the
/// play outputs after the history of plant.preload up to its last turning point
/// (from z = 0 at 0 V, the virgin stack), so that initial_play_state() is the play
/// state at rest after the whole history; demagnetised (the default): every play at
/// rest, the limit of ever more decaying cycles about rest (z_i = rest).
inline PrandtlIshlinskiiParams rest_pi_params(const StageChainSpec& c) {
  PrandtlIshlinskiiParams p;
  p.d = c.pzt.d;
  p.op = pi_operator(c);
  p.rate_gain = c.pi.rate_gain;
  p.rate_tau = c.pi.rate_tau;
  p.v0 = c.rest;
  if (c.preload.type == "demagnetised") {  // every play centred at rest: the limit of decaying cycles
    p.z0.assign(p.op.r.size(), c.rest);
    return p;
  }
  const std::vector<double> path = preload_path(c.preload, c.rest);
  p.z0.assign(p.op.r.size(), 0.0);
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    for (std::size_t i = 0; i < p.z0.size(); ++i) p.z0[i] = play_update(path[k], p.op.r[i], p.z0[i]);
  return p;
}

/// Γ (V) of the PI operator at voltage v with play outputs z: w0 v + Σ w_i z_i.
inline double pi_output(const PrandtlIshlinskiiOperator& op, double v, const std::vector<double>& z) {
  // One weight per play in a valid operator; the checks refuse a weights list of
  // another length, but the reach is still computed while they report it.
  double y = op.w0 * v;
  const std::size_t n = std::min(z.size(), op.w.size());
  for (std::size_t i = 0; i < n; ++i) y += op.w[i] * z[i];
  return y;
}

/// The steady positions the stage chain can hold, relative to rest (m), and what
/// bounds each end: the stroke at the amplifier's range limits from rest (through
/// the hysteresis, times the flexure's DC gain), the command bound ±u_bar, the DAC's
/// and the ADC's ranges.
struct StageTravel {
  double lo = 0, hi = 0;           ///< m
  std::string lo_limit, hi_limit;  ///< e.g. "amplifier.v_min = -20 V"
};
inline StageTravel stage_travel(const StageChainSpec& c, double u_bar) {
  double g = 0;
  for (const auto& m : c.flexure.modes) g += m.gain;
  const bool pi = c.pzt_model == "prandtl_ishlinskii";
  const double h0 = pi ? 0.0 : rest_h0(c);
  std::optional<PrandtlIshlinskiiParams> pp;
  std::vector<double> z_rest;
  if (pi) pp = rest_pi_params(c), z_rest = initial_play_state(*pp);
  const auto stroke = [&](double v) {
    if (pp) {
      // The monotone move from rest to v (rate independent: the static stroke).
      std::vector<double> z = z_rest;
      for (std::size_t i = 0; i < z.size(); ++i) z[i] = play_update(v, pp->op.r[i], z[i]);
      return g * pp->d * (pi_output(pp->op, v, z) - pi_output(pp->op, c.rest, z_rest));
    }
    return g * (c.pzt.d * (v - c.rest) - (bouc_wen_h_after(c.pzt, h0, c.rest, v) - h0));
  };
  StageTravel t;
  t.hi = stroke(c.amplifier.v_max);
  t.hi_limit = "amplifier.v_max = " + format_number(c.amplifier.v_max) + " V (the stroke there from rest)";
  t.lo = stroke(c.amplifier.v_min);
  t.lo_limit = "amplifier.v_min = " + format_number(c.amplifier.v_min) + " V (the stroke there from rest)";
  const auto tighter = [&](double hi, double lo, const std::string& what_hi, const std::string& what_lo) {
    if (hi < t.hi) t.hi = hi, t.hi_limit = what_hi;
    if (lo > t.lo) t.lo = lo, t.lo_limit = what_lo;
  };
  tighter(u_bar, -u_bar, "u_bar = " + format_number(u_bar) + " m (the command bound)",
          "u_bar = " + format_number(u_bar) + " m (the command bound)");
  tighter(c.dac.max, c.dac.min, "dac.max = " + format_number(c.dac.max) + " m (the DAC's range)",
          "dac.min = " + format_number(c.dac.min) + " m (the DAC's range)");
  tighter(c.sensor.range_max, c.sensor.range_min,
          "sensor.adc_max = " + format_number(c.sensor.range_max) + " m (the ADC's range)",
          "sensor.adc_min = " + format_number(c.sensor.range_min) + " m (the ADC's range)");
  return t;
}

/// Keys of plant.type plant1: (1).
template <class V>
void visit_plant1(V& v, PlantSpec& s) {
  v.number("tau0", s.tau0, Unit::Time, Constraint::positive(), "tau0 of (1): 1/((tau0 s + 1)^2 (tau1 s + 1)^3)");
  v.number("tau1", s.tau1, Unit::Time, Constraint::positive(), "tau1 of (1)");
}

/// Keys of plant.type state_space: (A, B, C[, D]) and the state labels.
template <class V>
void visit_state_space(V& v, PlantSpec& s) {
  v.matrix("A", s.A, Shape::square, "state matrix (n x n)", Need::required);
  v.matrix("B", s.B, Shape::column, "input matrix (n x 1)", Need::required);
  v.matrix("C", s.C, Shape::row, "output matrix (1 x n)", Need::required);
  v.matrix("D", s.D, Shape::row, "feedthrough (1 x 1); default 0");
  detail::check_state_space_shapes(v, s.A, s.B, s.C, &s.D);
  detail::visit_state_labels(v, s.state_names, s.state_units, s.A ? s.A->rows() : 0);
}

/// Keys of plant.type transfer_function: num/den or zeros/poles/gain.
template <class V>
void visit_transfer_function(V& v, PlantSpec& s) {
  v.numbers("num", s.num, Unit::Dimensionless, Constraint::any(),
            "numerator coefficients, descending powers of s (SI)");
  v.numbers("den", s.den, Unit::Dimensionless, Constraint::any(),
            "denominator coefficients, descending powers of s (SI); leading one != 0");
  v.numbers("zeros", s.zeros, Unit::Dimensionless, Constraint::any(), "real zeros in rad/s (instead of num/den)");
  v.numbers("poles", s.poles, Unit::Dimensionless, Constraint::any(), "real poles in rad/s (instead of num/den)");
  v.optional_number("gain", s.gain, Unit::Dimensionless, Constraint::not_zero(),
                    "gain k of k prod(s - z) / prod(s - p) (with zeros/poles)");
  const bool tf_form = !s.num.empty() || !s.den.empty();
  const bool zpk_form = !s.zeros.empty() || !s.poles.empty() || s.gain.has_value();
  const char* zpk_key = !s.zeros.empty() ? "zeros" : !s.poles.empty() ? "poles" : "gain";
  v.check(!(tf_form && zpk_form), zpk_key,
          [] { return "is given together with num/den: write one form only, num/den or zeros/poles/gain"; });
  v.check(tf_form || zpk_form, "type",
          [] { return "= transfer_function needs num and den, or poles and gain (and zeros)"; });
  if (tf_form && !zpk_form) {
    v.check(!s.num.empty(), "num", [] { return "is missing: den is given, num is needed too"; });
    v.check(!s.den.empty(), "den", [] { return "is missing: num is given, den is needed too"; });
    if (!s.den.empty()) v.check(s.den.front() != 0, "den", [] { return "has leading coefficient 0"; });
    std::size_t first = 0;
    while (first < s.num.size() && s.num[first] == 0) ++first;
    if (!s.num.empty()) {
      v.check(first < s.num.size(), "num", [] { return "is all zeros (the zero transfer function)"; });
      const std::size_t deg_num = s.num.size() - 1 - std::min(first, s.num.size() - 1);
      if (!s.den.empty())
        v.check(deg_num <= s.den.size() - 1, "num", [&] {
          return "has degree " + std::to_string(deg_num) + " > degree " + std::to_string(s.den.size() - 1) +
                 " of den: the transfer function must be proper";
        });
    }
  }
  if (zpk_form && !tf_form) {
    v.check(s.gain.has_value(), "gain", [] { return "is missing: the zeros/poles form needs gain"; });
    v.check(s.zeros.size() <= s.poles.size(), "zeros", [&] {
      return "has " + std::to_string(s.zeros.size()) + " entries, more than the " + std::to_string(s.poles.size()) +
             " poles: the transfer function must be proper";
    });
  }
}

/// The plant: its type (a name of the plant registry), the keys of that type, u_bar.
template <class V>
void visit(V& v, PlantSpec& s) {
  v.choice("type", s.type, plant_type_choices(), plant_type_doc());
  KeyVisitorFor<V> k(v);
  declare_plant_keys(k, s);
  v.number("u_bar", s.u_bar, Unit::Length, Constraint::positive(), "input saturation level: sat(u) clips at +-u_bar");
}

/// A weight matrix key (Q of nsc, lq and mpc): n×n for the design order n,
/// symmetric and positive definite.
template <class V>
void check_weight_matrix(V& v, const char* key, const Eigen::MatrixXd& Q, Eigen::Index n) {
  const bool square_n = Q.rows() == n && Q.cols() == n;
  v.check(square_n, key,
          [&] { return "is " + detail::shape_text(Q) + " but the design model has order " + std::to_string(n); });
  if (square_n) {
    const double asym = (Q - Q.transpose()).cwiseAbs().maxCoeff();
    const double scale = Q.cwiseAbs().maxCoeff();
    const bool symmetric = asym <= 1e-12 * scale;
    v.check(symmetric, key, [&] { return "is not symmetric (max |Q - Q^T| = " + format_number(asym) + ")"; });
    if (symmetric)
      v.check(Eigen::LLT<Eigen::MatrixXd>(Q).info() == Eigen::Success, key, [] { return "is not positive definite"; });
  }
}

/// The state source of a model-based controller (nsc, lq, mpc): timing (not for a
/// controller that is always sampled), state_source, observer, velocity_filter.
template <class V>
void visit_state_source(V& v, NscSpec& s, bool sampled_only) {
  if (sampled_only)
    v.excluded("timing", "this controller is always sampled at sampling.rate");
  else
    v.choice("timing", s.timing, {"continuous", "sampled"}, "continuous law, or sampled at sampling.rate with ZOH");
  v.choice("state_source", s.state_source, {"exact", "estimated", "observer"},
           "exact plant state, position plus filtered backward-difference velocity (estimated), "
           "or a sampled observer on the design model (observer)");
  if (s.state_source == "observer") {
    if (!sampled_only)
      v.check(s.timing == "sampled", "state_source", [] { return "= observer needs timing: sampled"; });
    v.section(
        "observer",
        [&] {
          choice(v, "design", s.observer_design, kObserverDesignNames, "steady-state Kalman filter, or pole placement");
          if (s.observer_design == ObserverDesign::Kalman) {
            v.number("process_noise", s.observer_process_rms, Unit::Length, Constraint::non_negative(),
                     "rms of the disturbance on the input (m), q = rms^2");
            v.optional_number("measurement_noise", s.observer_noise_rms, Unit::Length, Constraint::positive(),
                              "rms of the measurement noise (m), r = rms^2; default the sensor's noise (4.7 nm)");
            for (const char* k : {"omega", "zeta"}) v.excluded(k, "it applies only with design: luenberger");
          } else {
            v.number("omega", s.observer_omega, Unit::AngularFrequency, Constraint::positive(),
                     "natural frequency of the observer poles");
            v.number("zeta", s.observer_zeta, Unit::Dimensionless, Constraint::positive(),
                     "damping of the observer poles");
            for (const char* k : {"process_noise", "measurement_noise"})
              v.excluded(k, "it applies only with design: kalman");
          }
        },
        "the state observer (state_source: observer)");
  } else {
    v.excluded("observer", "it applies only with state_source: observer");
  }
  if (s.state_source == "estimated")
    v.number("velocity_filter", s.velocity_filter_hz, Unit::Frequency, Constraint::positive(),
             "cutoff (Hz, not angular) of the first-order filter after the backward difference");
  else
    v.excluded("velocity_filter", "it applies only with state_source: estimated");
}

/// Fields of nsc and lq controllers; `nsc` is true for nsc (switching between the
/// levels: interim levels, rho_n, switching rule), false for lq.
template <class V>
void visit(V& v, NscSpec& s, bool nsc) {
  v.section(
      "design_model", [&] { visit(v, s.design_model); }, "design model of the controller; default (35)");
  v.choice("checks", s.checks, {"strict", "warn"},
           "strict: (39) and (40) are errors; warn: they are warnings (they are sufficient for Q-bar > 0, "
           "not necessary for a stabilising Riccati solution), e.g. to reproduce the paper's omega = 2 pi 280");
  v.matrix("Q", s.Q, Shape::square, "explicit Q-bar (symmetric positive definite, n x n) instead of omega/zeta");
  if (s.Q) {
    v.excluded("omega", "Q is given (omega and zeta only parameterise Q-bar)");
    v.excluded("zeta", "Q is given (omega and zeta only parameterise Q-bar)");
    check_weight_matrix(v, "Q", *s.Q, design_order(s.design_model));
  } else {
    v.number("omega", s.omega, Unit::AngularFrequency, Constraint::positive(),
             "natural frequency of the level-0 closed-loop poles (-zeta +- j sqrt(1 - zeta^2)) omega; (39)");
    v.number("zeta", s.zeta, Unit::Dimensionless, Constraint::open_closed(0, 1),
             "damping ratio of the level-0 closed-loop poles; (40)");
    if (!s.design_model.A && s.design_model.fit == "none" && s.checks == "strict") {
      const double a1 = s.design_model.a1, a2 = s.design_model.a2;
      const double omega_min = std::sqrt(std::abs(a1));
      v.check(s.omega > omega_min, "omega", [&] {
        return "= " + detail::hz_text(s.omega) + " violates (39) omega > sqrt(|a1|) = " + detail::g6(omega_min) +
               " rad/s (a1 = " + format_number(a1) + " 1/s^2)";
      });
      if (s.omega > omega_min) {
        const double bound = (2 * a1 + a2 * a2) / (4 * s.omega * s.omega) + 0.5;
        v.check(s.zeta * s.zeta > bound, "zeta", [&] {
          return "= " + format_number(s.zeta) +
                 " violates (40) zeta^2 > (2 a1 + a2^2)/(4 omega^2) + 0.5 = " + detail::g6(bound) +
                 " (zeta^2 = " + detail::g6(s.zeta * s.zeta) + ", omega = " + detail::hz_text(s.omega) +
                 ", a1 = " + format_number(a1) + ", a2 = " + format_number(a2) + ")" +
                 (bound >= 1 ? ": no zeta <= 1 satisfies it, increase omega" : ": increase zeta or omega");
        });
      }
    }
  }
  v.number("r", s.r, Unit::Dimensionless, Constraint::positive(), "input weight r of the quadratic cost");
  if (nsc) {
    v.numbers("interim_rho", s.interim_rho, Unit::Dimensionless, Constraint::positive(),
              "over-saturation levels of interim controllers between K_0 and K_N (step 5)");
    v.integer("interim_count", s.interim_count, Constraint::non_negative(),
              "number of interim levels placed automatically (instead of interim_rho)");
    v.check(s.interim_rho.empty() || s.interim_count == 0, "interim_count", [&] {
      return "= " + std::to_string(s.interim_count) + " is given together with interim_rho: use one of them";
    });
    v.boolean("increase_omega", s.increase_omega, "raise omega until (49) holds, as in step 2 of Section 3.5");
    v.number("rho_margin", s.rho_margin, Unit::Dimensionless, Constraint::open_closed(0, 0.1),
             "relative margin by which rho_N is rounded up above the root of x0' P x0 = mu^2");
    v.optional_number("rho_n", s.rho_n, Unit::Dimensionless, Constraint::positive(),
                      "over-saturation level of the outer controller K_N instead of the least rho with x(0) "
                      "in X_rho (step 5 allows a larger one; the paper takes 13 at 500 nm); x(0) must lie in X_N");
  }
  visit_state_source(v, s, false);
  if (nsc) {
    choice(v, "switching", s.switching, kNscSwitchingNames,
           "switching rule: latch to inner levels only, or a hysteresis band on mu");
    if (s.switching == NscSwitching::Hysteresis)
      v.number("hysteresis", s.hysteresis, Unit::Dimensionless, Constraint::open(0, 1),
               "relative band on mu of the hysteresis switching rule");
    else
      v.excluded("hysteresis", "it applies only with switching: hysteresis");
  }
}

/// Fields of the mpc controller (controllers/mpc.hpp): the design model, the
/// horizon and weights, the rate bound, the QP's warm start; sampled at sampling.rate.
template <class V>
void visit_mpc(V& v, ControllerSpec& c) {
  MpcKeys& m = c.mpc;
  v.section(
      "design_model", [&] { visit(v, c.nsc.design_model); }, "design model of the controller; default (35)");
  v.integer("horizon", m.horizon, Constraint::positive(), "prediction horizon N, samples of 1/sampling.rate");
  v.check(m.horizon <= kMpcMaxHorizon, "horizon", [&] {
    return "= " + std::to_string(m.horizon) + " violates horizon <= " + std::to_string(kMpcMaxHorizon) +
           " (the dense QP is meant for short horizons)";
  });
  v.matrix("Q", m.Q, Shape::square, "state weight (n x n, symmetric positive definite, SI) instead of q_bandwidth");
  if (m.Q) {
    check_weight_matrix(v, "Q", *m.Q, design_order(c.nsc.design_model));
    v.excluded("q_bandwidth", "Q is given (q_bandwidth only parameterises the default Q)");
  } else {
    v.number("q_bandwidth", m.q_bandwidth, Unit::AngularFrequency, Constraint::positive(),
             "omega_q of the default Q: the output and its derivatives scaled by omega_q^-i");
  }
  v.number("r", m.r, Unit::Dimensionless, Constraint::positive(), "weight of the input deviation (u - u_r)^2");
  v.optional_number("rate_bound", m.rate_bound, Unit::Velocity, Constraint::positive(),
                    "bound on the command's rate: |u_k - u_k-1| <= rate_bound / sampling.rate");
  v.choice("warm_start", m.warm_start, {"none", "previous", "shifted"},
           "the QP's starting active set: none, the last sample's, or the last sample's moved one ahead");
  v.integer("max_qp_iterations", m.max_qp_iterations, Constraint::non_negative(),
            "QP steps per sample before the fallback (0: 5 (N + rows) + 10)");
  visit_state_source(v, c.nsc, true);
}

/// Fields of the ptos controller (controllers/ptos.hpp).
template <class V>
void visit_ptos(V& v, ControllerSpec& c) {
  PtosSpec& p = c.ptos;
  v.section(
      "design_model", [&] { visit(v, c.nsc.design_model); }, "design model of the controller; default (35)");
  v.number("omega", p.omega, Unit::AngularFrequency, Constraint::positive(),
           "natural frequency of the linear region's closed-loop poles");
  v.number("alpha", p.alpha, Unit::Dimensionless, Constraint::open(0, 1),
           "deceleration fraction: the braking curve uses alpha of the available deceleration");
  v.optional_number("zeta", p.zeta, Unit::Dimensionless, Constraint::positive(),
                    "damping of the linear region; default 1/sqrt(2 alpha), which makes y_l = a/k1");
  visit_state_source(v, c.nsc, false);
}

/// Fields of the cnf controller (controllers/cnf.hpp).
template <class V>
void visit_cnf(V& v, ControllerSpec& c) {
  CnfSpec& p = c.cnf;
  v.section(
      "design_model", [&] { visit(v, c.nsc.design_model); }, "design model of the controller; default (35)");
  v.number("omega", p.omega, Unit::AngularFrequency, Constraint::positive(),
           "natural frequency of the linear part's closed-loop poles (A + B F)");
  v.number("zeta", p.zeta, Unit::Dimensionless, Constraint::open_closed(0, 1),
           "damping of A + B F (low: a fast rise, which rho(e) damps near the target)");
  v.number("w1", p.w1, Unit::Dimensionless, Constraint::positive(),
           "weight of the position in W = diag(w1 omega^4, w2 omega^2)/b^2");
  v.number("w2", p.w2, Unit::Dimensionless, Constraint::positive(), "weight of the velocity in W");
  v.number("beta", p.beta, Unit::Dimensionless, Constraint::non_negative(),
           "size of the nonlinear gain: rho(e) = -beta |exp(-alpha |e|) - exp(-alpha |e0|)|");
  v.number("alpha_scale", p.alpha_scale, Unit::Dimensionless, Constraint::positive(),
           "alpha = alpha_scale / |e0|: how fast rho(e) changes over the step");
  v.boolean("require_invariant_set", p.require_invariant_set,
            "the design fails when x(0) lies outside the set where the linear part does not saturate");
  visit_state_source(v, c.nsc, false);
}

/// Fields of the time_optimal "controller" (scenarios/bound.hpp).
template <class V>
void visit_time_optimal(V& v, ControllerSpec& c) {
  v.number("tolerance", c.time_optimal.tolerance, Unit::Time, Constraint::positive(),
           "the bound's grid is halved until T* changes by less than this, and is finer");
}

/// Fields of pid and pid_aw controllers; `anti_windup` is true for pid_aw.
template <class V>
void visit(V& v, PidSpec& s, bool anti_windup) {
  v.number("kp", s.kp, Unit::Dimensionless, Constraint::non_negative(), "proportional gain (m/m)");
  v.number("ki", s.ki, Unit::InverseTime, Constraint::non_negative(),
           anti_windup ? "integral gain; > 0 for pid_aw" : "integral gain");
  v.number("kd", s.kd, Unit::Time, Constraint::non_negative(), "derivative gain");
  v.number("tf", s.tf, Unit::Time, Constraint::non_negative(),
           "time constant of the derivative filter kd s/(tf s + 1); > 0 when kd > 0");
  v.check(!(s.kd > 0) || s.tf > 0, "tf", [&] {
    return "= " + format_number(s.tf) + " s violates tf > 0 when kd > 0 (kd = " + format_number(s.kd) + " s)";
  });
  choice(v, "timing", s.timing, kPidTimingNames, "continuous law, or sampled at sampling.rate with ZOH");
  if (anti_windup) {
    v.check(s.ki > 0, "ki", [&] {
      return "= " + format_number(s.ki) + " 1/s violates ki > 0 for pid_aw (anti-windup acts on the integral)";
    });
    choice(v, "anti_windup", s.anti_windup, kAntiWindupNames, "anti-windup scheme of the integral");
    if (s.anti_windup == AntiWindup::BackCalculation)
      v.number("tt", s.tt, Unit::Time, Constraint::non_negative(),
               "tracking time constant; 0: sqrt(kd/ki) if kd > 0, else kp/ki if kp > 0, else 1/ki");
    else
      v.excluded("tt", "it applies only with anti_windup: back_calculation");
  }
}

/// Keys of controllers[].type open_loop: the input it drives and the sine.
template <class V>
void visit(V& v, OpenLoopSpec& o) {
  v.choice("input", o.input, {"position", "amplifier"},
           "position: the plant's command input (m); amplifier: a stage_chain's amplifier input (V)");
  const Unit u = o.input == "amplifier" ? Unit::Voltage : Unit::Length;
  v.section(
      "sine",
      [&] {
        v.number("offset", o.offset, u, Constraint::any(), "mean of the drive (m, or V for input: amplifier)");
        v.number("amplitude", o.amplitude, u, Constraint::not_zero(), "amplitude of the drive", Need::required);
        v.number("frequency", o.frequency, Unit::Frequency, Constraint::positive(), "frequency (Hz)");
      },
      "the drive offset + amplitude sin(2 pi f t - pi/2)", Need::required);
}

/// A controller: name, type (a name of the controller registry), the keys of that type.
template <class V>
void visit(V& v, ControllerSpec& s) {
  v.text("name", s.name, Charset::identifier, "unique controller name", Need::required);
  v.choice("type", s.type, controller_type_choices(), controller_type_doc(), Need::required);
  KeyVisitorFor<V> k(v);
  declare_controller_keys(k, s);
}

/// A visitor that writes the resolved YAML (it leaves out `type: step` of a case, so
/// that the resolved scenario of a file of steps is the one it was before case types).
template <class V>
concept WritesYaml = requires {
  V::kWritesYaml;
};

template <class V>
void visit(V& v, CaseSpec& s) {
  v.text("name", s.name, Charset::label,
         "case name; default step_<N>nm (N: the step in nm), staircase, triangle_<f>Hz, sine_<f>Hz");
  if (!(WritesYaml<V> && s.type == "step"))
    v.choice("type", s.type, Choices(kCaseTypes), "the reference: step (default), staircase, triangle or sine");
  const auto fail_if = [&](bool bad, const char* key, const std::function<std::string()>& message) {
    v.check(!bad, key, message);
  };
  if (s.type == "staircase") {
    v.numbers("levels", s.levels, Unit::Length, Constraint::any(), "the stairs' levels, from rest at 0");
    v.number("dwell", s.dwell, Unit::Time, Constraint::non_negative(), "how long each stair lasts (or dwells)");
    v.numbers("dwells", s.dwells, Unit::Time, Constraint::positive(), "how long each stair lasts, one per level");
    fail_if(s.levels.empty(), "levels", [] { return "is missing or empty: a staircase needs at least one level"; });
    for (std::size_t i = 0; i < s.levels.size(); ++i) {
      const double prev = i == 0 ? 0.0 : s.levels[i - 1];
      if (s.levels[i] == prev) {
        const std::string key = "levels[" + std::to_string(i) + "]";
        v.check(false, key, [&] {
          return "= " + format_number(s.levels[i]) + " m violates levels[" + std::to_string(i) + "] != " +
                 (i == 0 ? std::string("0 (the rest position the staircase starts from)")
                         : "levels[" + std::to_string(i - 1) + "] (a stair must change the level)");
        });
      }
    }
    fail_if(!s.dwells.empty() && s.dwell != 0, "dwells", [] { return "and dwell are both given: write one of them"; });
    fail_if(s.dwells.empty() && !(s.dwell > 0), "dwell",
            [&] { return "= " + format_number(s.dwell) + " s violates dwell > 0 (or give dwells, one per level)"; });
    fail_if(!s.dwells.empty() && s.dwells.size() != s.levels.size(), "dwells", [&] {
      return "has " + std::to_string(s.dwells.size()) + " entries, but levels has " + std::to_string(s.levels.size()) +
             ": give one dwell per level";
    });
    if (s.name.empty()) s.name = "staircase";
  } else if (s.type == "triangle") {
    v.number("amplitude", s.amplitude, Unit::Length, Constraint::not_zero(), "span of the scan: 0 to amplitude",
             Need::required);
    v.number("line_rate", s.line_rate, Unit::Frequency, Constraint::positive(),
             "lines per second; a line is a trace and a retrace of 1/(2 line_rate) each", Need::required);
    v.integer("lines", s.lines, Constraint::at_least(1), "number of lines");
    v.number("turnaround", s.turnaround, Unit::Dimensionless, Constraint{0.0, 0.5, false, true, false},
             "fraction of each trace and retrace left out of the error at each of its ends (0 <= f < 0.5)");
    if (s.name.empty() && s.line_rate > 0) s.name = "triangle_" + format_number(s.line_rate) + "Hz";
  } else if (s.type == "sine") {
    v.number("amplitude", s.amplitude, Unit::Length, Constraint::not_zero(), "peak of r = amplitude sin(2 pi f t)",
             Need::required);
    v.number("frequency", s.frequency, Unit::Frequency, Constraint::positive(), "frequency f of the reference",
             Need::required);
    v.integer("cycles", s.cycles, Constraint::at_least(2), "periods of the reference (>= 2)");
    v.integer("settle_cycles", s.settle_cycles, Constraint::at_least(0),
              "periods left out before the tracking error and the gain/phase fit");
    fail_if(s.cycles == 0, "cycles", [] { return "is missing: a sine case needs cycles (>= 2)"; });
    fail_if(s.cycles > 0 && s.settle_cycles >= s.cycles, "settle_cycles", [&] {
      return "= " + std::to_string(s.settle_cycles) + " violates settle_cycles < cycles = " + std::to_string(s.cycles) +
             " (at least one whole period is measured)";
    });
    if (s.name.empty() && s.frequency > 0) s.name = "sine_" + format_number(s.frequency) + "Hz";
  } else {
    v.number("step", s.step, Unit::Length, Constraint::any(),
             "reference step from 0; != 0 for closed loops, absent (0) for open_loop runs");
    if (s.name.empty() && s.step != 0) s.name = default_case_name(s.step);
  }
}

template <class V>
void visit(V& v, ChatterSpec& s) {
  v.integer("max_events", s.max_events, Constraint::at_least(1), "guard events allowed within window");
  v.number("window", s.window, Unit::Time, Constraint::positive(), "time window of the chattering test");
  choice(v, "policy", s.policy, kChatterPolicyNames, "on chattering: stop with an error, or latch the switch");
}

template <class V>
void visit(V& v, SolverSpec& s) {
  choice(v, "type", s.type, kSolverMethodNames,
         "integrator: SUNDIALS CVODE (BDF), Boost.Odeint, or exact (matrix exponentials between events, for "
         "loops that are affine between events; rtol and atol_scale do not apply)");
  v.number("rtol", s.rtol, Unit::Dimensionless, Constraint::closed(1e-14, 1e-2), "relative tolerance");
  v.number("atol_scale", s.atol_scale, Unit::Dimensionless, Constraint::open_closed(0, 1),
           "absolute tolerance of each state = atol_scale x its typical magnitude");
  // The exact solver has no tolerance: a tolerance written beside it would be ignored.
  const SolverSpec defaults;
  const auto no_tolerance = [&](const char* key, double value, double def) {
    v.check(s.type != SolverMethod::exact || value == def, key, [&, value] {
      return "= " + format_number(value) +
             ", but solver.type = exact has no tolerance (it is exact to rounding): leave " + key +
             " out, or use cvode or odeint";
    });
  };
  no_tolerance("rtol", s.rtol, defaults.rtol);
  no_tolerance("atol_scale", s.atol_scale, defaults.atol_scale);
  v.number("max_step", s.max_step, Unit::Time, Constraint::non_negative(), "largest step; 0: no limit");
  v.integer("max_steps", s.max_steps, Constraint::at_least(1), "most internal steps per output interval");
  v.section(
      "chatter", [&] { visit(v, s.chatter); }, "policy for a guard that fires too often");
}

template <class V>
void visit(V& v, OutputSpec& s) {
  v.text("file", s.file, Charset::nonempty, "HDF5 result file; default results/<scenario name>.h5");
  v.check(s.file.empty() || (s.file.size() > 3 && s.file.compare(s.file.size() - 3, 3, ".h5") == 0), "file",
          [&] { return "= " + s.file + " violates file ends in .h5 (an HDF5 result file; the CSV goes beside it)"; });
  v.number("grid", s.grid, Unit::Time, Constraint::positive(), "output time grid; <= duration");
}

template <class V>
void visit(V& v, StudyParameterSpec& p) {
  v.text("path", p.path, Charset::nonempty, "the perturbed key, in the syntax of --set (plant.a1, controllers[2].kp)",
         Need::required);
  v.texts("also", p.also, Charset::nonempty,
          "other keys set to the same value in each sample (one axis for several keys, such as the omega of two "
          "controllers); each in the unit of path");
  v.texts("levels", p.levels, Charset::nonempty,
          "method grid: the values of the key in the full factorial (quantities in its unit)");
  if (!p.levels.empty()) {
    v.excluded("distribution", "a parameter with levels is an axis of a grid study (method: grid)");
    return;
  }
  v.choice("distribution", p.distribution,
           {"normal", "uniform", "lognormal", "truncated_normal", "triangular", "discrete"},
           "the distribution the key is drawn from");
  const auto arg = [&](const char* key, std::string& x, const char* doc, Need need = Need::optional) {
    v.text(key, x, Charset::nonempty, doc, need);
  };
  const std::string& d = p.distribution;
  if (d == "normal" || d == "truncated_normal") {
    arg("mean", p.mean, "mean; default the nominal value (a quantity, or an offset such as \"-5 %\")");
    arg("sigma", p.sigma, "standard deviation: a quantity, or relative to the nominal value (\"3 %\")", Need::required);
  }
  if (d == "uniform" || d == "truncated_normal" || d == "triangular") {
    arg("low", p.low, "lower end: a quantity, or an offset from the nominal value (\"-5 %\")", Need::required);
    if (d == "triangular") arg("mode", p.mode, "the most likely value; default the nominal value");
    arg("high", p.high, "upper end: a quantity, or an offset from the nominal value (\"+5 %\")", Need::required);
  }
  if (d == "lognormal") {
    arg("median", p.median, "median; default the nominal value");
    v.number("sigma_log", p.sigma_log, Unit::Dimensionless, Constraint::non_negative(),
             "standard deviation of the natural log: X = median exp(sigma_log Z)", Need::required);
  }
  if (d == "discrete") {
    v.texts("values", p.values, Charset::nonempty, "the values to choose from (quantities in the key's unit)");
    v.numbers("weights", p.weights, Unit::Dimensionless, Constraint::non_negative(),
              "relative weights of the values; default equal");
  }
}

template <class V>
void visit(V& v, StudySpecSpec& c) {
  v.text("name", c.name, Charset::identifier, "name of the specification (a column of the table)", Need::required);
  v.choice("metric", c.metric, Choices(kStudyMetrics), "the metric it bounds");
  v.text("max", c.max, Charset::nonempty, "pass when metric <= max (a quantity in the metric's unit)");
  v.text("min", c.min, Charset::nonempty, "pass when metric >= min");
  v.check(c.max.empty() != c.min.empty(), c.max.empty() ? "max" : "min", [&] {
    return std::string(c.max.empty() ? "is missing" : "and max are both given") +
           ": a specification takes one bound, max or min";
  });
}

template <class V>
void visit(V& v, MonteCarloSpec& m) {
  v.choice("method", m.method, {"random", "lhs", "sobol", "grid", "saltelli"},
           "random, lhs (Latin hypercube), sobol (quasi-random, digitally shifted by the seed), grid (the full "
           "factorial of each parameter's levels), or saltelli (Sobol sensitivity indices: N base points of k + 2 "
           "samples each)");
  const bool grid = m.method == "grid";
  const bool saltelli = m.method == "saltelli";
  if (grid)
    v.excluded("samples", "a grid study has one sample per combination of the levels");
  else
    v.integer("samples", m.samples, Constraint::at_least(1),
              saltelli ? "number of base points N (the study runs N (k + 2) samples; a power of two)"
                       : "number of samples (draws of the parameters)");
  v.integer("seed", m.seed, Constraint::non_negative(), "seed of the draws and of each sample's sensor noise");
  v.choice("design", m.design, {"nominal", "per_sample"},
           "nominal: every controller is designed once on the nominal scenario; per_sample: on each sample");
  v.list("parameters", m.parameters, ListRule{0, nullptr},
         "the perturbed parameters; a scenario with none is no study");
  v.list("specs", m.specs, ListRule{0, nullptr}, "named specifications tested per run");
  if (grid || m.method == "lhs" || saltelli)
    v.excluded("stop", grid       ? "a grid study runs every combination"
                       : saltelli ? "the samples of a Saltelli design are not independent draws (A_B^i shares all "
                                    "columns but one with A), so the stop rule's interval does not hold for them"
                                  : "the strata of a Latin hypercube depend on N");
  else
    v.section(
        "stop",
        [&] {
          v.number("width", m.stop_width, Unit::Dimensionless, Constraint{0.0, 1.0, false, true, false},
                   "stop once every spec's 95 % Wilson interval of the failure probability is narrower; 0: never");
        },
        "early stop, checked at 1024, 2048, 4096, ... samples");
  v.section(
      "traces",
      [&] {
        v.integer("first", m.traces_first, Constraint::at_least(0), "keep the full traces of the first K samples");
        v.integer("worst", m.traces_worst, Constraint::at_least(0),
                  "keep the full traces of the K samples with the longest settling time per controller (runs "
                  "that failed or did not settle first)");
      },
      "traces kept by a study (none by default)");
  v.number("position_limit", m.position_limit, Unit::Length, Constraint::non_negative(),
           "a run whose |y| exceeds it fails as unstable and stops; 0: no limit");
  for (std::size_t i = 0; i < m.parameters.size(); ++i) {
    const StudyParameterSpec& p = m.parameters[i];
    const std::string at = "parameters[" + std::to_string(i) + "]";
    if (grid)
      v.check(!p.levels.empty(), at, [&] { return "has no levels: method grid takes the levels of each parameter"; });
    else
      v.check(p.levels.empty(), at + ".levels",
              [&] { return "are for method: grid, but method is " + m.method + "; give a distribution instead"; });
    for (std::size_t j = 0; j < i; ++j)
      if (m.parameters[j].path == p.path && !p.path.empty()) {
        v.check(false, at + ".path",
                [&] { return "= " + p.path + " is perturbed twice (also parameters[" + std::to_string(j) + "])"; });
        break;
      }
  }
  for (std::size_t i = 0; i < m.specs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (m.specs[j].name == m.specs[i].name) {
        v.check(false, "specs[" + std::to_string(i) + "].name",
                [&] { return "= " + m.specs[i].name + " is used twice (also specs[" + std::to_string(j) + "])"; });
        break;
      }
}

template <class V>
void visit(V& v, TuneParameterSpec& p) {
  v.text("key", p.key, Charset::nonempty, "a key of the tuned controller (kp, ki, omega, zeta, ...)", Need::required);
  v.text("low", p.low, Charset::nonempty, "lower end of the box (a quantity in the key's unit)", Need::required);
  v.text("high", p.high, Charset::nonempty, "upper end of the box", Need::required);
  v.choice("scale", p.scale, {"auto", "log", "linear"},
           "search log(x) or x; auto: log when low > 0 and high/low >= 10");
}

template <class V>
void visit(V& v, TuneSpec& t) {
  v.text("controller", t.controller, Charset::nonempty, "the controller to tune (pztsim tune --controller overrides)");
  v.choice("objective", t.objective, {"total", "mean", "worst", "iae", "p95"},
           "minimised: total, mean or worst settling time over the cases, iae (sum of IAE/|step|), or p95 (the "
           "sum over the cases of the 95th percentile over montecarlo samples)");
  v.list("parameters", t.parameters, ListRule{0, nullptr},
         "the free parameters and their boxes; default: the type's free parameters in their documented box");
  v.section(
      "constraints",
      [&] {
        v.boolean("no_saturation", t.no_saturation,
                  "the command never exceeds u_bar in any case (peak_abs_command <= u_bar)");
        v.text("overshoot", t.overshoot, Charset::nonempty, "the largest overshoot allowed (\"5 %\" or 0.05)");
        v.boolean("stable", t.stable, "the loop on the plant linearised at rest is stable (no saturation)");
        v.text("command_rate", t.command_rate, Charset::nonempty,
               "the largest peak command rate allowed (a quantity in m/s)");
      },
      "what every tuned point must satisfy");
  v.section(
      "search",
      [&] {
        v.choice("global", t.global, {"crs", "direct", "none"},
                 "global search: crs (controlled random search with local mutation, seeded), direct (DIRECT-L), or "
                 "none");
        v.choice("local", t.local, {"sbplx", "neldermead", "cobyla", "none"},
                 "local refinement from the best (up to 3 distinct) feasible points of the global search");
        v.integer("evaluations", t.evaluations, Constraint::at_least(0), "evaluations of the global search");
        v.integer("local_evaluations", t.local_evaluations, Constraint::at_least(0),
                  "evaluations of the local refinement");
        v.integer("seed", t.seed, Constraint::non_negative(), "seed of the random draws of crs");
      },
      "the NLopt search");
  v.integer("samples", t.samples, Constraint::at_least(2),
            "objective p95: Monte Carlo samples of the montecarlo section per evaluation");
}

template <class V>
void visit(V& v, Scenario& s) {
  v.text("name", s.name, Charset::name, "scenario name", Need::required);
  v.text("description", s.description, Charset::any, "free text");
  v.section(
      "plant", [&] { visit(v, s.plant); }, "the plant and its input saturation", Need::required);
  v.list("controllers", s.controllers, ListRule{1, nullptr}, "controllers to compare (>= 1)", Need::required);
  v.list("cases", s.cases, ListRule{1, "step"}, "reference steps (>= 1): {name, step} or a bare \"500 nm\"",
         Need::required);
  v.number("duration", s.duration, Unit::Time, Constraint::positive(), "simulated time per case");
  v.section(
      "sampling",
      [&] {
        v.number("rate", s.sample_rate, Unit::Frequency, Constraint::positive(), "sample rate of timing: sampled");
      },
      "the sampled controller clock");
  v.section(
      "solver", [&] { visit(v, s.solver); }, "the ODE integrator");
  v.section(
      "output", [&] { visit(v, s.output); }, "the result file");
  v.section(
      "metrics",
      [&] {
        v.number("settle_band", s.settle_band, Unit::Length, Constraint::positive(),
                 "settling band: settled when |y - r| <= settle_band from then on");
        v.choice("settle_on", s.settle_on, {"y", "y_meas"},
                 "the position settling is judged on: y, the true position, or y_meas, the measured one (sampled, "
                 "quantised, noisy), as an experiment judges it; with y_meas the file keeps the true one beside it");
      },
      "performance metrics");
  v.section(
      "comparison",
      [&] {
        v.text("baseline", s.baseline, Charset::identifier,
               "controller the others are compared with; default the first");
        v.boolean("bound", s.bound,
                  "pztsim run adds the time-optimal bound of each case (a time_optimal run named 'bound'; "
                  "seconds per case, cached within the process)");
      },
      "the comparison table");
  v.integer("seed", s.seed, Constraint::non_negative(), "seed of the random streams");
  v.section(
      "bode",
      [&] {
        auto& b = s.bode;
        v.number("f_min", b.f_min, Unit::Frequency, Constraint::positive(), "lowest frequency (Hz)");
        v.number("f_max", b.f_max, Unit::Frequency, Constraint::positive(),
                 "highest frequency of the linearised response");
        v.check_pair(
            b.f_min < b.f_max, "f_max",
            [&] {
              return "= " + format_number(b.f_max) + " Hz violates f_max > f_min = " + format_number(b.f_min) + " Hz";
            },
            "f_min",
            [&] {
              return "= " + format_number(b.f_min) + " Hz violates f_min < f_max = " + format_number(b.f_max) + " Hz";
            });
        v.integer("points", b.points, Constraint::closed(2, 100000), "log-spaced points of the linearised response");
        v.boolean("sweep", b.sweep, "also simulate a sine sweep of the nonlinear plant");
        v.integer("sweep_points", b.sweep_points, Constraint::closed(1, 1000), "log-spaced sweep frequencies");
        v.number("sweep_f_max", b.sweep_f_max, Unit::Frequency, Constraint::positive(), "highest sweep frequency");
        v.check(b.sweep_f_max >= b.f_min && b.sweep_f_max <= b.f_max, "sweep_f_max", [&] {
          return "= " + format_number(b.sweep_f_max) + " Hz violates f_min <= sweep_f_max <= f_max (" +
                 format_number(b.f_min) + " ... " + format_number(b.f_max) + " Hz)";
        });
        v.number("amplitude", b.amplitude, Unit::Length, Constraint::positive(), "sine amplitude of the sweep command");
        v.integer("settle_periods", b.settle_periods, Constraint::at_least(1), "periods simulated before measuring");
        v.number("settle_time", b.settle_time, Unit::Time, Constraint::non_negative(),
                 "settle at least this long before measuring");
        v.integer("measure_periods", b.measure_periods, Constraint::at_least(1), "whole periods measured");
        v.integer("samples_per_period", b.samples_per_period, Constraint::at_least(8),
                  "uniform samples per period for the correlation");
        v.choice("reference", b.reference, {"none", "plant1"},
                 "a reference response beside the plant's: none, or the paper's plant (1) (Fig. 2)");
      },
      "the frequency response of pztsim bode");
  v.section(
      "montecarlo", [&] { visit(v, s.montecarlo); }, "a Monte Carlo study (pztsim montecarlo)");
  v.section(
      "tune", [&] { visit(v, s.tune); }, "what pztsim tune minimises, under which constraints");

  if (s.output.file.empty() && !s.name.empty()) s.output.file = "results/" + s.name + ".h5";
  if (s.baseline.empty() && !s.controllers.empty()) s.baseline = s.controllers.front().name;

  std::vector<std::string> names;
  for (std::size_t i = 0; i < s.controllers.size(); ++i) {
    const std::string& n = s.controllers[i].name;
    for (std::size_t j = 0; j < i; ++j)
      if (s.controllers[j].name == n) {
        v.check(false, "controllers[" + std::to_string(i) + "].name",
                [&] { return "= " + n + " is used twice (also controllers[" + std::to_string(j) + "].name)"; });
        break;
      }
    names.push_back(n);
  }
  std::optional<StageTravel> travel;
  if (s.plant.type == "stage_chain" && !s.cases.empty()) travel = stage_travel(s.plant.chain, s.plant.u_bar);
  for (std::size_t i = 0; i < s.cases.size(); ++i) {
    const CaseSpec& k = s.cases[i];
    const std::string at = "cases[" + std::to_string(i) + "]";
    if (k.type != "step") {
      for (const auto& c : s.controllers)
        if (!c.type.empty() && !controller_follows(c.type, k.type)) {
          v.check(false, at + ".type", [&] {
            return "= " + k.type + " (case '" + k.name + "'), but controller '" + c.name + "' (" + c.type +
                   ") follows only " + controller_case_types(c.type) +
                   " references: use a step case, or a controller that follows a " + k.type + " (docs/controllers.md)";
          });
          break;
        }
      const double length = case_reference_length(k);
      v.check(length <= s.duration * (1 + 1e-12), at + ".type", [&] {
        return "= " + k.type + " (case '" + k.name + "') lasts " + format_number(length) +
               " s, longer than duration = " + format_number(s.duration) +
               " s: lengthen duration or shorten the reference";
      });
      v.check(!s.bound, at + ".type", [&] {
        return "= " + k.type + " (case '" + k.name +
               "'), but comparison.bound is true: the time-optimal bound is defined for step cases only";
      });

      v.check(s.tune.controller.empty(), at + ".type", [&] {
        return "= " + k.type + " (case '" + k.name + "'), but tune.controller = " + s.tune.controller +
               ": pztsim tune minimises step metrics, so it takes step cases only";
      });
      if (travel) {
        const StageTravel& t = *travel;
        const std::pair<double, double> span = case_reference_range(k);
        const double lo = span.first, hi = span.second;  // not a structured binding: a lambda captures them
        v.check(hi <= t.hi && lo >= t.lo, at + ".type", [&] {
          return "= " + k.type + " (case '" + k.name + "') spans " + format_value(lo * 1e6, 4) + " um ... " +
                 format_value(hi * 1e6, 4) +
                 " um, beyond the stage's reach from rest (plant.rest = " + format_number(s.plant.chain.rest) +
                 " V): " + format_value(t.lo * 1e6, 4) + " um ... " + format_value(t.hi * 1e6, 4) + " um";
        });
      }
      continue;
    }
    for (const auto& c : s.controllers) {
      const bool open = !controller_needs_step(c.type);
      if (open && k.step != 0) {
        v.check(false, at + ".step", [&] {
          return "= " + format_number(k.step) + " m, but controller '" + c.name +
                 "' is open_loop (driven by its sine): leave step out of its cases";
        });
        break;
      }
      if (!open && k.step == 0 && !c.type.empty()) {
        v.check(false, at + ".step",
                [&] { return "is 0 or missing, but controller '" + c.name + "' (" + c.type + ") needs a step != 0"; });
        break;
      }
    }
    v.check(!k.name.empty(), at + ".name", [] { return "is missing: a case without a step needs a name"; });
    if (travel && k.step != 0) {
      const StageTravel& t = *travel;
      v.check(k.step <= t.hi && k.step >= t.lo, at + ".step", [&] {
        return "= " + format_number(k.step) +
               " m is beyond the stage's reach: from rest (plant.rest = " + format_number(s.plant.chain.rest) +
               " V) it holds " + format_value(t.lo * 1e6, 4) + " um ... " + format_value(t.hi * 1e6, 4) +
               " um, and the " + (k.step > t.hi ? "upper" : "lower") + " end is set by plant." +
               (k.step > t.hi ? t.hi_limit : t.lo_limit);
      });
    }
  }
  {
    KeyVisitorFor<V> k(v);
    for (std::size_t i = 0; i < s.controllers.size(); ++i) declare_controller_rules(k, s, s.controllers[i], i);
  }
  for (std::size_t i = 0; i < s.cases.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (s.cases[j].name == s.cases[i].name) {
        v.check(false, "cases[" + std::to_string(i) + "].name", [&] {
          return "= " + s.cases[i].name + " is used twice (also cases[" + std::to_string(j) +
                 "]): give the cases distinct names";
        });
        break;
      }
  if (!s.controllers.empty()) {
    bool found = false;
    for (const auto& n : names) found = found || n == s.baseline;
    v.check(found, "comparison.baseline", [&] {
      std::string list;
      for (const auto& n : names) {
        if (!list.empty()) list += ", ";
        list += n;
      }
      const auto near = closest_match(s.baseline, names);
      return "= " + s.baseline + " names no controller" + (near ? "; did you mean '" + *near + "'?" : "") +
             " (controllers: " + list + ")";
    });
  }
  v.check(s.output.grid <= s.duration, "output.grid", [&] {
    return "= " + format_number(s.output.grid) +
           " s violates grid <= duration (duration = " + format_number(s.duration) + " s)";
  });
}

}  // namespace pztsim::scenario
