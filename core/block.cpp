#include "core/block.hpp"

#include "core/error.hpp"

namespace pztsim {

namespace {
int find_port(const std::vector<PortDecl>& ports, const std::string& name) {
  for (std::size_t i = 0; i < ports.size(); ++i)
    if (ports[i].name == name) return static_cast<int>(i);
  return -1;
}
std::string port_list(const std::vector<PortDecl>& ports) {
  std::string s;
  for (const auto& p : ports) s += (s.empty() ? "" : ", ") + p.name;
  return s.empty() ? "(none)" : s;
}
}  // namespace

int Block::input_index(const std::string& port) const {
  int i = find_port(inputs_, port);
  if (i < 0)
    throw SimulationError("block '" + name_ + "' (" + kind() + ") has no input port '" + port +
                          "'; its inputs are: " + port_list(inputs_));
  return i;
}

int Block::output_index(const std::string& port) const {
  int i = find_port(outputs_, port);
  if (i < 0)
    throw SimulationError("block '" + name_ + "' (" + kind() + ") has no output port '" + port +
                          "'; its outputs are: " + port_list(outputs_));
  return i;
}

int Block::declare_state(StateDecl s) {
  if (!(s.typical > 0.0))
    throw SimulationError("block '" + name_ + "': state '" + s.name + "' needs a positive typical magnitude");
  states_.push_back(std::move(s));
  return static_cast<int>(states_.size()) - 1;
}
int Block::declare_discrete(DiscreteDecl d) {
  discrete_.push_back(std::move(d));
  return static_cast<int>(discrete_.size()) - 1;
}
int Block::declare_input(PortDecl p) {
  inputs_.push_back(std::move(p));
  return static_cast<int>(inputs_.size()) - 1;
}
int Block::declare_output(PortDecl p) {
  outputs_.push_back(std::move(p));
  return static_cast<int>(outputs_.size()) - 1;
}
void Block::declare_parameter(ParamDecl p) { params_.push_back(std::move(p)); }
int Block::declare_guard(GuardDecl g) {
  guards_.push_back(std::move(g));
  return static_cast<int>(guards_.size()) - 1;
}
void Block::declare_sample_period(double ts) {
  if (!(ts > 0.0)) throw SimulationError("block '" + name_ + "': sample period must be > 0 s");
  sample_period_ = ts;
}

}  // namespace pztsim
