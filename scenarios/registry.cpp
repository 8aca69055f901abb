#include "scenarios/registry.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "scenarios/builtin_types.hpp"

namespace pztsim::scenario {

namespace {

// ---------------------------------------------------------------------------------
// The built-in types: their keys (the visit functions of scenario.hpp) and rules
// ---------------------------------------------------------------------------------

void observer_delay_rule(KeyVisitor& v, const Scenario& s, const ControllerSpec& c, std::size_t) {
  if (c.nsc.state_source == "observer" && is_stage_chain(s.plant))
    v.check(s.plant.chain.dac.delay_samples == 1, "plant.dac.delay_samples", [&] {
      return "= " + std::to_string(s.plant.chain.dac.delay_samples) + " but controller '" + c.name +
             "' uses state_source: observer, which assumes the DAC's one sample of computation delay";
    });
}

void open_loop_rules(KeyVisitor& v, const Scenario& s, const ControllerSpec& c, std::size_t i) {
  v.check(s.duration >= 2.0 / c.open_loop.frequency, "duration", [&] {
    return "= " + format_number(s.duration) + " s is shorter than two periods of controller '" + c.name +
           "' (sine frequency " + format_number(c.open_loop.frequency) +
           " Hz): the hysteresis loop is measured over the last of at least two periods";
  });
  if (c.open_loop.input == "amplifier")
    v.check(is_stage_chain(s.plant), "controllers[" + std::to_string(i) + "].input",
            [&] { return "= amplifier needs plant.type stage_chain (plant.type is " + s.plant.type + ")"; });
}

// ---------------------------------------------------------------------------------
// The tables. Sorted by name; `listed` is the position in the choice lists and the
// key's meaning, the order in which these types have always been documented.
// ---------------------------------------------------------------------------------

std::vector<PlantType> builtin_plant_types() {
  return {
      {.name = "model35",
       .summary = "model35 (35)",
       .schema = [](KeyVisitor& v, PlantSpec& p) { visit_companion(v, p.model35); },
       .build = build_model35_plant,
       .holds_state = true,
       .linear = true,
       .listed = 0},
      {.name = "plant1",
       .summary = "plant1 (1)",
       .schema = [](KeyVisitor& v, PlantSpec& p) { visit_plant1(v, p); },
       .build = build_plant1_plant,
       .linear = true,
       .state_note = " gives [y, dy/dt] only",
       .listed = 1},
      {.name = "stage_chain",
       .summary = "stage_chain",
       .schema = [](KeyVisitor& v, PlantSpec& p) { visit(v, p.chain); },
       .build = build_stage_chain_plant,
       .stage_chain = true,
       .listed = 4},
      {.name = "state_space",
       .summary = "state_space",
       .schema = [](KeyVisitor& v, PlantSpec& p) { visit_state_space(v, p); },
       .build = build_state_space_plant,
       .holds_state = true,
       .linear = true,
       .listed = 2},
      {.name = "transfer_function",
       .summary = "transfer_function",
       .schema = [](KeyVisitor& v, PlantSpec& p) { visit_transfer_function(v, p); },
       .build = build_transfer_function_plant,
       .linear = true,
       .state_note = "'s states are those of its canonical form, not the design model's",
       .listed = 3},
  };
}

/// The case types the feedback controllers that read r(t) follow (docs/controllers.md).
const std::vector<std::string> kAllCaseTypes{"step", "staircase", "triangle", "sine"};

std::vector<ControllerType> builtin_controller_types() {
  return {
      {.name = "cnf",
       .summary = "cnf (composite nonlinear feedback)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit_cnf(v, c); },
       .build = build_cnf_loop,
       .prepare = prepare_cnf,
       .rules = observer_delay_rule,
       .listed = 7},
      {.name = "lq",
       .summary = "lq (level-0 LQ only)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit(v, c.nsc, false); },
       .build = build_lq_loop,
       .prepare = prepare_lq,
       .design = lq_design,
       .rules = observer_delay_rule,
       .case_types = kAllCaseTypes,
       .listed = 1},
      {.name = "mpc",
       .summary = "mpc (model predictive control, sampled)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit_mpc(v, c); },
       .build = build_mpc_loop,
       .prepare = prepare_mpc,
       .rules = observer_delay_rule,
       .listed = 5},
      {.name = "nsc",
       .summary = "nsc (nested switching)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit(v, c.nsc, true); },
       .build = build_nsc_loop,
       .prepare = prepare_nsc,
       .design = nsc_design,
       .rules = observer_delay_rule,
       .case_types = kAllCaseTypes,
       .listed = 0},
      {.name = "open_loop",
       .summary = "open_loop (a sine drives the plant, no feedback)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit(v, c.open_loop); },
       .build = build_open_loop,
       .rules = open_loop_rules,
       .drives_amplifier = [](const ControllerSpec& c) { return c.open_loop.input == "amplifier"; },
       .needs_step = false,
       .listed = 4},
      {.name = "pid",
       .summary = "pid",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit(v, c.pid, false); },
       .build = build_pid_loop,
       .prepare = prepare_pid,
       .case_types = kAllCaseTypes,
       .listed = 2},
      {.name = "pid_aw",
       .summary = "pid_aw (PID with anti-windup)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit(v, c.pid, true); },
       .build = build_pid_aw_loop,
       .prepare = prepare_pid_aw,
       .case_types = kAllCaseTypes,
       .listed = 3},
      {.name = "ptos",
       .summary = "ptos (proximate time-optimal servomechanism)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit_ptos(v, c); },
       .build = build_ptos_loop,
       .prepare = prepare_ptos,
       .rules = observer_delay_rule,
       .listed = 6},
      {.name = "time_optimal",
       .summary = "time_optimal (the time-optimal bound's input, open loop)",
       .schema = [](KeyVisitor& v, ControllerSpec& c) { visit_time_optimal(v, c); },
       .build = build_time_optimal_loop,
       .prepare = prepare_time_optimal,
       .listed = 8},
  };
}

// ---------------------------------------------------------------------------------
// The registry of one category
// ---------------------------------------------------------------------------------

template <class Row>
class Registry {
 public:
  Registry(std::string category, std::string doc_prefix, std::vector<Row> rows)
      : category_(std::move(category)), doc_prefix_(std::move(doc_prefix)) {
    for (auto& r : rows) insert(std::move(r));
  }

  const std::vector<Row>& rows() const { return rows_; }

  const Row* find(std::string_view name) const {
    const auto it =
        std::lower_bound(rows_.begin(), rows_.end(), name, [](const Row& r, std::string_view n) { return r.name < n; });
    return it != rows_.end() && it->name == name ? &*it : nullptr;
  }

  /// A row added at run time: listed after the built-in types.
  void add(Row row) {
    row.listed = kListedAfterBuiltins;
    insert(std::move(row));
  }

  void remove(std::string_view name) {
    const Row* r = find(name);
    const std::string what = category_ + " type '" + std::string(name) + "'";
    if (r == nullptr) throw std::invalid_argument(what + " is not registered");
    if (r->listed != kListedAfterBuiltins) throw std::invalid_argument(what + " is built in");
    rows_.erase(rows_.begin() + (r - rows_.data()));
    relist();
  }

  const std::vector<std::string_view>& listed() const { return listed_; }
  const std::string& doc() const { return doc_; }

 private:
  /// Adds a row in name order; a row without a summary is shown by its name.
  void insert(Row row) {
    const std::string what = category_ + " type '" + row.name + "'";
    if (!charset_allows(Charset::identifier, row.name))
      throw std::invalid_argument(what + ": the name must match " + std::string(charset_rule(Charset::identifier)));
    if (find(row.name) != nullptr) throw std::invalid_argument(what + " is registered already");
    if (!row.schema) throw std::invalid_argument(what + " has no schema");
    if (!row.build) throw std::invalid_argument(what + " has no factory");
    if (row.summary.empty()) row.summary = row.name;
    const auto at = std::lower_bound(rows_.begin(), rows_.end(), row.name,
                                     [](const Row& r, const std::string& n) { return r.name < n; });
    rows_.insert(at, std::move(row));
    relist();
  }

  /// The choice list and the key's meaning: by `listed`, then by name.
  void relist() {
    std::vector<const Row*> order;
    for (const auto& r : rows_) order.push_back(&r);
    std::stable_sort(order.begin(), order.end(), [](const Row* a, const Row* b) { return a->listed < b->listed; });
    listed_.clear();
    doc_ = doc_prefix_;
    for (std::size_t i = 0; i < order.size(); ++i) {
      listed_.emplace_back(order[i]->name);
      doc_ += (i ? ", " : "") + order[i]->summary;
    }
  }

  std::string category_, doc_prefix_;
  std::vector<Row> rows_;
  std::vector<std::string_view> listed_;  ///< views of the names in rows_
  std::string doc_;
};

Registry<PlantType>& plants() {
  static Registry<PlantType> r("plant", "plant model: ", builtin_plant_types());
  return r;
}

Registry<ControllerType>& controllers() {
  static Registry<ControllerType> r("controller", "", builtin_controller_types());
  return r;
}

template <class Row>
std::vector<std::string> names_of(const std::vector<Row>& rows) {
  std::vector<std::string> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r.name);
  return out;
}

}  // namespace

const std::vector<PlantType>& plant_type_table() { return plants().rows(); }
const std::vector<ControllerType>& controller_type_table() { return controllers().rows(); }
const PlantType* find_plant_type(std::string_view name) { return plants().find(name); }
const ControllerType* find_controller_type(std::string_view name) { return controllers().find(name); }
void add_plant_type(PlantType row) { plants().add(std::move(row)); }
void add_controller_type(ControllerType row) { controllers().add(std::move(row)); }
void remove_plant_type(std::string_view name) { plants().remove(name); }
void remove_controller_type(std::string_view name) { controllers().remove(name); }
std::vector<std::string> plant_types() { return names_of(plants().rows()); }
std::vector<std::string> controller_types() { return names_of(controllers().rows()); }

bool is_stage_chain(const PlantSpec& p) {
  const PlantType* t = find_plant_type(p.type);
  return t != nullptr && t->stage_chain;
}

// The registry's part in the schema (scenario.hpp).

Choices plant_type_choices() { return Choices(plants().listed()); }
const std::string& plant_type_doc() { return plants().doc(); }
Choices controller_type_choices() { return Choices(controllers().listed()); }
const std::string& controller_type_doc() { return controllers().doc(); }

void declare_plant_keys(KeyVisitor& v, PlantSpec& p) {
  if (const PlantType* t = find_plant_type(p.type)) t->schema(v, p);
}

void declare_controller_keys(KeyVisitor& v, ControllerSpec& c) {
  if (const ControllerType* t = find_controller_type(c.type)) t->schema(v, c);
}

void declare_controller_rules(KeyVisitor& v, const Scenario& s, const ControllerSpec& c, std::size_t i) {
  if (const ControllerType* t = find_controller_type(c.type); t != nullptr && t->rules) t->rules(v, s, c, i);
}

bool controller_needs_step(std::string_view type) {
  const ControllerType* t = find_controller_type(type);
  return t == nullptr || t->needs_step;
}

bool controller_follows(std::string_view type, std::string_view case_type) {
  if (case_type == "step") return true;
  const ControllerType* t = find_controller_type(type);
  if (t == nullptr) return true;  // an unknown type is reported at its own key
  return std::find(t->case_types.begin(), t->case_types.end(), case_type) != t->case_types.end();
}

std::string controller_case_types(std::string_view type) {
  const ControllerType* t = find_controller_type(type);
  std::string out = "step";
  if (t != nullptr)
    for (const auto& c : t->case_types)
      if (c != "step") out += ", " + c;
  return out;
}

}  // namespace pztsim::scenario
