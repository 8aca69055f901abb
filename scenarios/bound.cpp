#include "scenarios/bound.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <optional>

#include "core/error.hpp"
#include "core/parallel.hpp"
#include "pztsim/version.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/registry.hpp"
#include "scenarios/runner.hpp"

namespace pztsim::scenario {

namespace {

/// The first nsc or lq controller (the types with a design model), or nullptr.
const ControllerSpec* model_based_controller(const Scenario& s) {
  for (const auto& c : s.controllers)
    if (const ControllerType* t = find_controller_type(c.type); t != nullptr && t->design) return &c;
  return nullptr;
}

/// Bumped when the bound's algorithm or this file format changes: the cache on
/// disk then misses instead of answering with an older method's T*.
constexpr std::uint32_t kCacheFormat = 1;

/// The exact bytes of the problem and the options that shape the result (a cache
/// key; keep_trajectory is not in it: a result with the trajectory answers both).
std::string cache_key(const TimeOptimalProblem& p, const TimeOptimalOptions& o) {
  std::string k = std::string("pztsim ") + kVersion + " time_optimal_bound format ";
  k += std::to_string(kCacheFormat);
  k.push_back('\0');
  auto put = [&](const void* data, std::size_t n) { k.append(static_cast<const char*>(data), n); };
  auto put_matrix = [&](const Eigen::MatrixXd& m) {
    const std::int64_t dims[2] = {m.rows(), m.cols()};
    put(dims, sizeof dims);
    put(m.data(), sizeof(double) * static_cast<std::size_t>(m.size()));
  };
  put_matrix(p.A);
  put_matrix(p.B);
  put_matrix(p.C);
  put_matrix(p.D);
  const double v[] = {p.u_bar, p.step, p.band, p.duration, o.tolerance, o.trajectory_margin};
  put(v, sizeof v);
  const std::int32_t n[] = {o.initial_intervals, o.max_intervals};
  put(n, sizeof n);
  return k;
}

// ---- The cache on disk ------------------------------------------------------
//
// DIR/bounds/HASH.bound: the magic line, a byte-order mark (uint32 0x01020304), the
// key (uint64 length, bytes), then the result: has_trajectory, reachable, converged
// (uint8); t_star, tolerance, change, h (double); lp_solves (int32); the grids
// (uint64 count; each intervals, lp_solves int32, h, t_star, seconds double); u and
// y (uint64 count, doubles). Native doubles: the file is a cache of this machine.

constexpr char kMagic[] = "pztsim time-optimal bound cache\n";
constexpr std::uint32_t kByteOrder = 0x01020304u;

std::filesystem::path& cache_dir() {
  static std::filesystem::path dir;
  return dir;
}

/// FNV-1a, 64 bits: names the file only (the key inside decides a hit).
std::uint64_t fnv1a(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::filesystem::path cache_file(const std::string& key) {
  char name[32];
  std::snprintf(name, sizeof name, "%016llx.bound", static_cast<unsigned long long>(fnv1a(key)));
  return cache_dir() / "bounds" / name;
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void put_doubles(const std::vector<double>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    if (!v.empty()) out.append(reinterpret_cast<const char*>(v.data()), sizeof(double) * v.size());
  }
  std::string out;
};

/// Reads what Writer wrote; any overrun makes ok false.
class Reader {
 public:
  explicit Reader(const std::string& bytes) : in_(bytes) {}
  template <class T>
  T get() {
    T v{};
    if (!take(&v, sizeof v)) ok = false;
    return v;
  }
  std::vector<double> get_doubles() {
    const auto n = get<std::uint64_t>();
    if (!ok || n > (in_.size() - at_) / sizeof(double)) {
      ok = false;
      return {};
    }
    std::vector<double> v(static_cast<std::size_t>(n));
    take(v.data(), sizeof(double) * v.size());
    return v;
  }
  bool take(void* dst, std::size_t n) {
    if (n > in_.size() - at_) return false;
    if (n == 0) return true;  // an empty vector's data() may be null: no memcpy
    std::memcpy(dst, in_.data() + at_, n);
    at_ += n;
    return true;
  }
  bool at_end() const { return at_ == in_.size(); }
  bool ok = true;

 private:
  const std::string& in_;
  std::size_t at_ = 0;
};

std::string serialise(const std::string& key, const TimeOptimalResult& r, bool has_trajectory) {
  Writer w;
  w.out = kMagic;
  w.put(kByteOrder);
  w.put(static_cast<std::uint64_t>(key.size()));
  w.out += key;
  w.put(static_cast<std::uint8_t>(has_trajectory));
  w.put(static_cast<std::uint8_t>(r.reachable));
  w.put(static_cast<std::uint8_t>(r.converged));
  w.put(r.t_star);
  w.put(r.tolerance);
  w.put(r.change);
  w.put(r.h);
  w.put(static_cast<std::int32_t>(r.lp_solves));
  w.put(static_cast<std::uint64_t>(r.grids.size()));
  for (const auto& g : r.grids) {
    w.put(static_cast<std::int32_t>(g.intervals));
    w.put(static_cast<std::int32_t>(g.lp_solves));
    w.put(g.h);
    w.put(g.t_star);
    w.put(g.seconds);
  }
  w.put_doubles(r.u);
  w.put_doubles(r.y);
  return w.out;
}

/// The cached result of `key` if the file holds exactly that key (and the
/// trajectory when it is asked for); nullopt otherwise.
std::optional<TimeOptimalResult> read_cached(const std::string& key, bool need_trajectory, bool* has_trajectory) {
  std::ifstream in(cache_file(key), std::ios::binary);
  if (!in) return std::nullopt;
  const std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::size_t magic = sizeof kMagic - 1;
  if (bytes.compare(0, magic, kMagic) != 0) return std::nullopt;
  Reader r(bytes);
  std::string skip(magic, '\0');
  r.take(skip.data(), magic);
  if (r.get<std::uint32_t>() != kByteOrder) return std::nullopt;
  const auto key_size = r.get<std::uint64_t>();
  if (!r.ok || key_size != key.size()) return std::nullopt;
  std::string stored(key.size(), '\0');
  if (!r.take(stored.data(), stored.size()) || stored != key) return std::nullopt;
  TimeOptimalResult res;
  *has_trajectory = r.get<std::uint8_t>() != 0;
  res.reachable = r.get<std::uint8_t>() != 0;
  res.converged = r.get<std::uint8_t>() != 0;
  res.t_star = r.get<double>();
  res.tolerance = r.get<double>();
  res.change = r.get<double>();
  res.h = r.get<double>();
  res.lp_solves = r.get<std::int32_t>();
  const auto grids = r.get<std::uint64_t>();
  for (std::uint64_t i = 0; r.ok && i < grids && i < 64; ++i) {
    TimeOptimalGrid g;
    g.intervals = r.get<std::int32_t>();
    g.lp_solves = r.get<std::int32_t>();
    g.h = r.get<double>();
    g.t_star = r.get<double>();
    g.seconds = r.get<double>();
    res.grids.push_back(g);
  }
  if (grids >= 64) return std::nullopt;
  res.u = r.get_doubles();
  res.y = r.get_doubles();
  if (!r.ok || !r.at_end() || (need_trajectory && !*has_trajectory)) return std::nullopt;
  return res;
}

/// Writes the file through a temporary one and a rename; failures are left out.
void write_cached(const std::string& key, const TimeOptimalResult& r, bool has_trajectory) {
  namespace fs = std::filesystem;
  static std::atomic<unsigned> serial{0};
  const fs::path file = cache_file(key);
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) return;
  fs::path tmp = file;
  tmp += "." + std::to_string(static_cast<long>(::getpid())) + "." + std::to_string(serial++) + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    const std::string bytes = serialise(key, r, has_trajectory);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      fs::remove(tmp, ec);
      return;
    }
  }
  fs::rename(tmp, file, ec);
  if (ec) fs::remove(tmp, ec);
}

struct MemoryEntry {
  std::shared_ptr<const TimeOptimalResult> result;
  bool has_trajectory = false;
};

}  // namespace

void set_bound_cache_directory(const std::filesystem::path& dir) { cache_dir() = dir; }

const std::filesystem::path& bound_cache_directory() { return cache_dir(); }

std::filesystem::path default_bound_cache_directory() {
  if (const char* d = std::getenv("PZTSIM_CACHE_DIR")) {
    const std::string v = d;
    if (v.empty() || v == "off") return {};
    return v;
  }
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x != nullptr && *x != '\0')
    return std::filesystem::path(x) / "pztsim";
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0')
    return std::filesystem::path(h) / ".cache" / "pztsim";
  return {};
}

std::shared_ptr<const TimeOptimalResult> cached_time_optimal_bound(const TimeOptimalProblem& p,
                                                                   const TimeOptimalOptions& o, bool* cached) {
  static std::mutex mu;
  static std::map<std::string, MemoryEntry> memory;
  const std::string key = cache_key(p, o);
  const bool need = o.keep_trajectory;
  if (cached != nullptr) *cached = true;
  {
    const std::lock_guard<std::mutex> lock(mu);
    if (const auto it = memory.find(key); it != memory.end() && (it->second.has_trajectory || !need))
      return it->second.result;
  }
  std::shared_ptr<const TimeOptimalResult> r;
  bool has_trajectory = false;
  if (!cache_dir().empty())
    if (auto disk = read_cached(key, need, &has_trajectory))
      r = std::make_shared<const TimeOptimalResult>(std::move(*disk));
  if (!r) {
    if (cached != nullptr) *cached = false;
    r = std::make_shared<const TimeOptimalResult>(time_optimal_bound(p, o));
    has_trajectory = need;
    if (!cache_dir().empty()) write_cached(key, *r, has_trajectory);
  }
  const std::lock_guard<std::mutex> lock(mu);
  MemoryEntry& e = memory[key];
  if (!e.result || (has_trajectory && !e.has_trajectory)) e = {r, has_trajectory};
  return e.result;
}

TimeOptimalProblem bound_problem(const Scenario& s, const CaseSpec& k, std::string* basis, bool* certified) {
  TimeOptimalProblem p;
  const PlantType* t = find_plant_type(s.plant.type);
  if (t != nullptr && t->linear) {
    const LinearModel m = linearize_plant_at_rest(s).model;
    p.A = m.A;
    p.B = m.B;
    p.C = m.C;
    p.D = m.D;
    if (basis != nullptr) *basis = "plant";
    if (certified != nullptr) *certified = true;
  } else {
    const ControllerSpec* c = model_based_controller(s);
    if (c == nullptr)
      throw ScenarioError(s.source_file, std::nullopt, std::nullopt,
                          "plant.type = " + s.plant.type +
                              " is nonlinear and has no certified time-optimal bound; pztsim bound gives the "
                              "bound of an nsc or lq controller's design model instead, and this scenario has none");
    const nsc::DesignModel dm = design_model_for(s, *c);
    p.A = dm.A;
    p.B = dm.B;
    p.C = dm.C;
    p.D = Eigen::MatrixXd::Zero(1, 1);
    if (basis != nullptr) *basis = "design model of controller '" + c->name + "'";
    if (certified != nullptr) *certified = false;
  }
  p.u_bar = s.plant.u_bar;
  p.step = k.step;
  p.band = s.settle_band;
  p.duration = s.duration;
  return p;
}

ScenarioBounds scenario_bounds(const Scenario& s, const BoundOptions& o) {
  ScenarioBounds out;
  out.u_bar = s.plant.u_bar;
  out.band = s.settle_band;
  out.duration = s.duration;
  std::vector<TimeOptimalProblem> problems;
  for (std::size_t i = 0; i < s.cases.size(); ++i)
    if (s.cases[i].type != "step")
      throw ScenarioError(s.source_file, std::nullopt, std::nullopt,
                          "cases[" + std::to_string(i) + "].type = " + s.cases[i].type + " (case '" + s.cases[i].name +
                              "'): the time-optimal bound is defined for step cases only");
  for (const auto& k : s.cases) problems.push_back(bound_problem(s, k, &out.basis, &out.certified));
  out.cases.resize(s.cases.size());
  TimeOptimalOptions to;
  to.tolerance = o.tolerance;
  to.max_intervals = o.max_intervals;
  to.keep_trajectory = o.keep_trajectory;
  // The cases on o.threads threads (core/parallel.hpp): an error is that of the first
  // case in order that fails, as on one thread; the progress comes as cases finish.
  std::mutex mu;
  parallel_for(problems.size(), o.threads, [&](std::size_t i) {
    bool cached = false;
    CaseBound b{s.cases[i].name, s.cases[i].step, *cached_time_optimal_bound(problems[i], to, &cached), cached};
    const std::lock_guard<std::mutex> lock(mu);
    out.cases[i] = std::move(b);
    if (o.progress) o.progress(out.cases[i]);
  });
  return out;
}

}  // namespace pztsim::scenario
