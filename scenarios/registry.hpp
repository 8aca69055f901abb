#pragma once
/// \file
/// The registries of plant types (plant.type) and controller types
/// (controllers[].type): the one place that maps a type's name to everything the
/// scenario layer and the CLI do with it. Each is one visible table, sorted by name,
/// in registry.cpp (the built-in types; no static self-registration), to which
/// add_plant_type() and add_controller_type() add rows at run time.
///
/// A row holds
/// - name and summary: the value of the `type` key, and the text that the key's
///   meaning shows for it ("nsc (nested switching)");
/// - schema: the declaration of the type's own keys, through KeyVisitor (the visitor
///   protocol of scenario.hpp behind virtual functions), so that the YAML reader, the
///   resolved-YAML writer, --set, validate(), parameter paths and the `pztsim list`
///   listing all see them;
/// - factory: the blocks of the type in the loop (ControllerLoop below; a plant's
///   factory returns its PlantPorts);
/// - for a controller, its design report (design: the NSC design that
///   `pztsim design`, `pztsim validate` and the run record report; none for types
///   without one) and the flags that the runner and the CLI ask;
/// - for a plant, the flags that the state sources and the stage-chain parts ask.
///
/// Parameters of a type. The built-in types keep their fields in ControllerSpec and
/// PlantSpec (nsc, pid, open_loop; model35, A/B/C/D, chain, ...). A type added at
/// run time brings its own parameter struct P: its schema declares P's keys into
/// `spec.params.use<P>()` (a TypeParams, a copyable type-erased holder that the spec
/// owns), and its factory reads `spec.params.find<P>()`. Nothing in ControllerSpec
/// or PlantSpec changes for it: a new type is one new file (its struct, schema and
/// factory) plus one table row — in registry.cpp, or by add_controller_type().
///
/// Order. The tables, rows() and the `pztsim list` listing are sorted by name. The
/// lists in messages ("valid: ..."), the options of the `type` key and its meaning
/// show the built-in types in the order they have always been documented (each
/// built-in row's `listed` position), then the added types by name, so that the
/// messages of existing scenarios do not change.
///
/// add_*_type() is meant for start-up (a program or test registering its types before
/// it loads scenarios); it is not safe against concurrent loads.

#include <any>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "controllers/nsc_design.hpp"
#include "core/diagram.hpp"
#include "output/run_record.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

/// `listed` of the rows added at run time: after the built-in types, by name.
inline constexpr int kListedAfterBuiltins = std::numeric_limits<int>::max();

/// One plant type.
struct PlantType {
  std::string name{};
  std::string summary{};  ///< in the meaning of plant.type; empty: the name
  /// The keys under plant besides type and u_bar.
  std::function<void(KeyVisitor&, PlantSpec&)> schema{};
  /// Adds the plant's blocks (PlantBuild: the scenario whose plant keys it reads;
  /// amplifier_input and inner_loop only for stage_chain).
  std::function<PlantPorts(const PlantBuild&, Diagram&)> build{};
  /// The physical stage chain: the DAC at its command input, the sensor's ADC at
  /// sampling.rate, the amplifier (its limits), the stage's travel.
  bool stage_chain = false;
  /// Its state vector "x" can be a design model's state (state_source: exact) when
  /// the orders agree.
  bool holds_state = false;
  /// Linear from its command input to its position (pztsim bound certifies a
  /// time-optimal bound for it: scenarios/bound.hpp).
  bool linear = false;
  /// For the error of state_source: exact on a plant that does not hold the state:
  /// what follows "plant <name>" ("'s states are those of its canonical form, ...").
  /// Empty: " has N states" for holds_state, else " has no state of the design model".
  std::string state_note{};
  int listed = kListedAfterBuiltins;
};

class ControllerLoop;

/// One controller type.
struct ControllerType {
  std::string name{};
  std::string summary{};  ///< in the meaning of controllers[].type; empty: the name
  /// The keys under controllers[i] besides name and type.
  std::function<void(KeyVisitor&, ControllerSpec&)> schema{};
  /// Adds the controller's blocks and closes the loop (ControllerLoop).
  std::function<void(ControllerLoop&)> build{};
  /// The type's design for a case on the design basis (block_factories.hpp,
  /// DesignedController): whatever its factory reads through
  /// ControllerLoop::designed().as<T>(). Runs once per (controller, case), however
  /// many plants the design then faces. Empty: the factory designs nothing.
  std::function<std::any(const Scenario& basis, const ControllerSpec&, const CaseSpec&)> prepare{};
  /// The design report: the NSC/LQ design for a case (throws DesignError). Empty for
  /// types without a design: `pztsim design` skips them.
  std::function<nsc::Design(const Scenario&, const ControllerSpec&, const CaseSpec&)> design{};
  /// Rules between the controller's keys and the rest of the scenario, declared as
  /// checks at top-level key paths; index is the controller's index. May be empty.
  std::function<void(KeyVisitor&, const Scenario&, const ControllerSpec&, std::size_t index)> rules{};
  /// True when the command is a voltage at a stage chain's amplifier input (the
  /// chain is then built without its inner loop). Empty: the position command input.
  std::function<bool(const ControllerSpec&)> drives_amplifier{};
  /// False for a type driven by its own signal: its cases have no step, a step
  /// smaller than the settling band is no mistake (open_loop).
  bool needs_step = true;
  /// The case types (CaseSpec::type) its loop follows besides step: the types whose
  /// factory feeds the reference r(t) to the controller (docs/controllers.md). Empty:
  /// steps only; a case of another type is a scenario error at cases[i].type.
  std::vector<std::string> case_types{};
  int listed = kListedAfterBuiltins;
};

/// The rows, sorted by name.
const std::vector<PlantType>& plant_type_table();
const std::vector<ControllerType>& controller_type_table();
/// The row of a name, or nullptr.
const PlantType* find_plant_type(std::string_view name);
const ControllerType* find_controller_type(std::string_view name);
/// Adds a row, keeping the table sorted. Throws std::invalid_argument for a name
/// that is not [A-Za-z0-9_]+ or is taken, and for a row without schema or factory.
void add_plant_type(PlantType row);
void add_controller_type(ControllerType row);
/// Removes a row added at run time (a test's own type, when the test ends). Throws
/// std::invalid_argument for a built-in type or a name not in the table.
void remove_plant_type(std::string_view name);
void remove_controller_type(std::string_view name);
/// The names, sorted (for listings).
std::vector<std::string> plant_types();
std::vector<std::string> controller_types();

/// True when the scenario's plant is the physical stage chain (its row's flag).
bool is_stage_chain(const PlantSpec& p);

/// What a controller type's factory builds the loop of one run with. A feedback type
/// adds, in this order, the reference (add_step_reference), its own blocks, the
/// command clip (add_saturation), the plant (plant(), unless it is a stage chain,
/// which is there already: its sensor must tick before the controller that reads
/// it), connects them and calls close_loop(); it then records its own signals in
/// layout(). A type that drives the plant without the clip connects the plant's
/// command input itself and calls finish_open_loop().
class ControllerLoop {
 public:
  ControllerLoop(const Scenario& plant, const DesignedController& d, const CaseSpec& k, Diagram& dg,
                 output::RunRecord& rec);

  /// The scenario of the plant (the one the controller faces; its design basis may be
  /// another, the nominal one): plant keys, sampling rate, seed.
  const Scenario& scenario() const { return s_; }
  /// The controller's keys, as designed.
  const ControllerSpec& controller() const { return d_.spec; }
  /// The controller as designed (its prepared value: designed().as<T>()).
  const DesignedController& designed() const { return d_; }
  const CaseSpec& run_case() const { return k_; }
  Diagram& diagram() { return dg_; }
  output::RunRecord& record() { return rec_; }
  LoopLayout& layout() { return lay_; }
  /// "controllers[i]", the key path of the controller (for ConfigIssue).
  const std::string& path() const { return d_.path; }
  bool stage_chain() const { return chain_; }

  /// The plant's ports; the plant is added on the first call (a stage chain before
  /// the factory runs). amplifier_input: see PlantType::build.
  const PlantPorts& plant(bool amplifier_input = false);
  /// Block "ref": output "r", the case's reference: for a step case Reference::step
  /// (the step from t = 0); for the other case types a CaseReference
  /// (models/reference.hpp), which also has the output "segment".
  void add_step_reference();
  /// Block "sat": sigma_p at +-plant.u_bar, input "u", outputs "y" and "clipped".
  void add_saturation();
  /// Connects sat.y to the plant's command input (through the DAC, added now, for a
  /// stage chain), finalizes the diagram and records the plant's signals, r = ref.r,
  /// u = sat.y and the clip; the command before the clip is command_block.command_port.
  void close_loop(const std::string& command_block = "controller", const std::string& command_port = "u");
  /// Finalizes a diagram whose plant input the factory has connected, and records
  /// the plant's signals; r, u and the clip are the factory's to set.
  void finish_open_loop();

 private:
  void record_plant_signals();
  const Scenario& s_;
  const DesignedController& d_;
  const CaseSpec& k_;
  Diagram& dg_;
  output::RunRecord& rec_;
  LoopLayout lay_;
  bool chain_;
  bool plant_added_ = false;
  PlantPorts plant_;
};

}  // namespace pztsim::scenario
