#include "core/diagram.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "core/error.hpp"

namespace pztsim {

int Diagram::add(std::shared_ptr<const Block> block) {
  if (finalized_) throw SimulationError("diagram: cannot add blocks after finalize()");
  for (const auto& b : blocks_)
    if (b->name() == block->name()) throw SimulationError("diagram: two blocks are named '" + block->name() + "'");
  blocks_.push_back(std::move(block));
  return static_cast<int>(blocks_.size()) - 1;
}

int Diagram::block_index(const std::string& name) const {
  for (std::size_t i = 0; i < blocks_.size(); ++i)
    if (blocks_[i]->name() == name) return static_cast<int>(i);
  std::string known;
  for (const auto& b : blocks_) known += (known.empty() ? "" : ", ") + b->name();
  throw SimulationError("diagram: no block named '" + name + "' (blocks: " + known + ")");
}

void Diagram::connect(const std::string& from_block, const std::string& output, const std::string& to_block,
                      const std::string& input) {
  if (finalized_) throw SimulationError("diagram: cannot connect after finalize()");
  const int f = block_index(from_block);
  const int t = block_index(to_block);
  const int o = blocks_[f]->output_index(output);
  const int i = blocks_[t]->input_index(input);
  for (const auto& c : connections_)
    if (c.to == t && c.in == i)
      throw SimulationError("diagram: input '" + to_block + "." + input + "' is connected twice");
  const int wo = blocks_[f]->outputs()[o].width, wi = blocks_[t]->inputs()[i].width;
  if (wo != wi)
    throw SimulationError("diagram: width mismatch connecting '" + from_block + "." + output + "' (" +
                          std::to_string(wo) + ") to '" + to_block + "." + input + "' (" + std::to_string(wi) + ")");
  connections_.push_back({f, o, t, i});
}

void Diagram::finalize() {
  if (finalized_) return;
  const int nb = num_blocks();
  x_off_.assign(nb, 0);
  d_off_.assign(nb, 0);
  g_off_.assign(nb, 0);
  y_off_.assign(nb, 0);
  n_x_ = n_d_ = n_sig_ = n_g_ = 0;
  std::vector<std::vector<int>> port_off(nb);
  for (int b = 0; b < nb; ++b) {
    const Block& blk = *blocks_[b];
    x_off_[b] = n_x_;
    n_x_ += static_cast<int>(blk.states().size());
    d_off_[b] = n_d_;
    n_d_ += static_cast<int>(blk.discrete_states().size());
    g_off_[b] = n_g_;
    n_g_ += static_cast<int>(blk.guards().size());
    y_off_[b] = n_sig_;
    for (const auto& p : blk.outputs()) {
      port_off[b].push_back(n_sig_);
      n_sig_ += p.width;
    }
  }
  // Inputs: every one connected exactly once.
  in_off_.assign(nb, {});
  in_w_.assign(nb, {});
  std::string unconnected;
  for (int b = 0; b < nb; ++b) {
    const auto& ins = blocks_[b]->inputs();
    in_off_[b].assign(ins.size(), -1);
    in_w_[b].assign(ins.size(), 0);
    for (std::size_t i = 0; i < ins.size(); ++i) in_w_[b][i] = ins[i].width;
  }
  for (const auto& c : connections_) in_off_[c.to][c.in] = port_off[c.from][c.out];
  for (int b = 0; b < nb; ++b)
    for (std::size_t i = 0; i < in_off_[b].size(); ++i)
      if (in_off_[b][i] < 0)
        unconnected += (unconnected.empty() ? "" : ", ") + blocks_[b]->name() + "." + blocks_[b]->inputs()[i].name;
  if (!unconnected.empty()) throw SimulationError("diagram: unconnected input port(s): " + unconnected);

  // Topological order over direct-feedthrough edges (Kahn; ties by insertion order).
  std::vector<std::vector<int>> succ(nb);
  std::vector<int> indeg(nb, 0);
  for (const auto& c : connections_)
    if (blocks_[c.to]->direct_feedthrough(c.in)) {
      succ[c.from].push_back(c.to);
      ++indeg[c.to];
    }
  order_.clear();
  std::vector<int> remaining = indeg;
  std::vector<bool> done(nb, false);
  for (int step = 0; step < nb; ++step) {
    int pick = -1;
    for (int b = 0; b < nb; ++b)
      if (!done[b] && remaining[b] == 0) {
        pick = b;
        break;
      }
    if (pick < 0) break;
    done[pick] = true;
    order_.push_back(pick);
    for (int s : succ[pick]) --remaining[s];
  }
  if (static_cast<int>(order_.size()) != nb) {
    // Peel off blocks that only feed the cycle; what is left has a loop through it.
    std::vector<bool> in_loop(nb, false);
    for (int b = 0; b < nb; ++b) in_loop[b] = !done[b];
    bool changed = true;
    while (changed) {
      changed = false;
      for (int b = 0; b < nb; ++b) {
        if (!in_loop[b]) continue;
        bool has_succ = false;
        for (int s : succ[b]) has_succ |= in_loop[s];
        if (!has_succ) {
          in_loop[b] = false;
          changed = true;
        }
      }
    }
    std::string names;
    for (int b = 0; b < nb; ++b)
      if (in_loop[b]) names += (names.empty() ? "" : " -> ") + blocks_[b]->name();
    throw SimulationError("diagram: algebraic loop through direct-feedthrough blocks: " + names);
  }
  // Live blocks: the least fixed point of "not held, or reads an input from a live
  // block" over every connection (feedthrough or not: a sampled block may read a held
  // input without declaring feedthrough).
  live_.assign(nb, 0);
  for (int b = 0; b < nb; ++b) {
    const Block& blk = *blocks_[b];
    if (!blk.outputs_held_between_events()) {
      live_[b] = 1;
    } else if (!blk.states().empty()) {
      throw SimulationError("diagram: block '" + blk.name() + "' (" + blk.kind() +
                            ") declares its outputs held between events but has continuous states");
    }
  }
  for (bool grew = true; grew;) {
    grew = false;
    for (const auto& c : connections_)
      if (live_[c.from] != 0 && live_[c.to] == 0 && blocks_[c.to]->outputs_read_input(c.in)) {
        live_[c.to] = 1;
        grew = true;
      }
  }
  slots_.clear();
  slot_pos_.assign(nb, 0);
  live_slots_.clear();
  state_slots_.clear();
  guard_slots_.clear();
  in_flat_off_.clear();
  in_flat_w_.clear();
  for (int b : order_) {
    const Block& blk = *blocks_[b];
    BlockSlot s;
    s.block = &blk;
    s.index = b;
    s.x_off = x_off_[b];
    s.nx = static_cast<int>(blk.states().size());
    s.d_off = d_off_[b];
    s.nd = static_cast<int>(blk.discrete_states().size());
    s.y_off = y_off_[b];
    s.ny = (b + 1 < nb ? y_off_[b + 1] : n_sig_) - y_off_[b];
    s.g_off = g_off_[b];
    s.ng = static_cast<int>(blk.guards().size());
    s.in_pos = static_cast<int>(in_flat_off_.size());
    s.n_in = static_cast<int>(in_off_[b].size());
    in_flat_off_.insert(in_flat_off_.end(), in_off_[b].begin(), in_off_[b].end());
    in_flat_w_.insert(in_flat_w_.end(), in_w_[b].begin(), in_w_[b].end());
    slot_pos_[b] = static_cast<int>(slots_.size());
    slots_.push_back(s);
    if (live_[b] != 0) live_slots_.push_back(s);
    if (s.nx > 0) state_slots_.push_back(s);
    if (s.ng > 0) guard_slots_.push_back(s);
  }
  // The live blocks' outputs as few ranges of Context::signals (outputs are laid out
  // by insertion index, adjacent live blocks merge).
  live_ranges_.clear();
  for (int b = 0; b < nb; ++b) {
    if (live_[b] == 0) continue;
    const int off = y_off_[b], w = (b + 1 < nb ? y_off_[b + 1] : n_sig_) - off;
    if (w == 0) continue;
    if (!live_ranges_.empty() && live_ranges_.back().offset + live_ranges_.back().width == off)
      live_ranges_.back().width += w;
    else
      live_ranges_.push_back({off, w});
  }
  finalized_ = true;
}

SignalRef Diagram::signal(const std::string& block, const std::string& output) const {
  const int b = block_index(block);
  const int o = blocks_[b]->output_index(output);
  int off = y_off_[b];
  for (int k = 0; k < o; ++k) off += blocks_[b]->outputs()[k].width;
  return {off, blocks_[b]->outputs()[o].width};
}

int Diagram::state_index(const std::string& block, const std::string& state) const {
  const int b = block_index(block);
  const auto& st = blocks_[b]->states();
  for (std::size_t i = 0; i < st.size(); ++i)
    if (st[i].name == state) return x_off_[b] + static_cast<int>(i);
  throw SimulationError("diagram: block '" + block + "' has no state '" + state + "'");
}

int Diagram::discrete_index(const std::string& block, const std::string& name) const {
  const int b = block_index(block);
  const auto& ds = blocks_[b]->discrete_states();
  for (std::size_t i = 0; i < ds.size(); ++i)
    if (ds[i].name == name) return d_off_[b] + static_cast<int>(i);
  throw SimulationError("diagram: block '" + block + "' has no discrete state '" + name + "'");
}

Context Diagram::make_context() const {
  if (!finalized_) throw SimulationError("diagram: make_context() before finalize()");
  Context c;
  c.x.resize(n_x_);
  c.d.resize(n_d_);
  c.signals.assign(n_sig_, std::numeric_limits<double>::quiet_NaN());
  for (int b = 0; b < num_blocks(); ++b) {
    const auto& st = blocks_[b]->states();
    for (std::size_t i = 0; i < st.size(); ++i) c.x[x_off_[b] + i] = st[i].initial;
    const auto& ds = blocks_[b]->discrete_states();
    for (std::size_t i = 0; i < ds.size(); ++i) c.d[d_off_[b] + i] = ds[i].initial;
  }
  return c;
}

void Diagram::evaluate(double t, const double* x, const double* d, double* signals) const {
  // Every output starts as NaN, so an output a block forgets to write is caught below.
  std::fill(signals, signals + n_sig_, std::numeric_limits<double>::quiet_NaN());
  // The flat layout of finalize(): one virtual call per block and nothing else.
  for (const BlockSlot& s : slots_) evaluate_slot(s, t, x, d, signals);
  check_finite(t, signals);
}

void Diagram::evaluate_live(double t, const double* x, const double* d, double* signals) const {
  // The held blocks' outputs stay as the full evaluation left them (finite: it
  // checked them); only the live ones are refilled with NaN and recomputed.
  for (const SignalRef& r : live_ranges_)
    std::fill(signals + r.offset, signals + r.offset + r.width, std::numeric_limits<double>::quiet_NaN());
  for (const BlockSlot& s : live_slots_) evaluate_slot(s, t, x, d, signals);
  // Only the live outputs can have changed; the held ones passed the full check.
  std::uint64_t nan_bits = 0;
  for (const SignalRef& r : live_ranges_) nan_bits |= nan_mask(signals + r.offset, r.width);
  if ((nan_bits >> 63) != 0) check_finite(t, signals);
}

void Diagram::evaluate_from(int b, double t, const double* x, const double* d, double* signals) const {
  const auto first = slots_.begin() + slot_pos_[b];
  for (auto s = first; s != slots_.end(); ++s)
    std::fill(signals + s->y_off, signals + s->y_off + s->ny, std::numeric_limits<double>::quiet_NaN());
  for (auto s = first; s != slots_.end(); ++s) evaluate_slot(*s, t, x, d, signals);
  check_finite(t, signals);
}

void Diagram::evaluate_slot(const BlockSlot& s, double t, const double* x, const double* d, double* signals) const {
  s.block->outputs(t, ConstVec(x + s.x_off, static_cast<std::size_t>(s.nx)),
                   ConstVec(d + s.d_off, static_cast<std::size_t>(s.nd)), inputs_of(s, signals),
                   MutVec(signals + s.y_off, static_cast<std::size_t>(s.ny)));
}

std::uint64_t Diagram::nan_mask(const double* v, int n) {
  // Branch-free, on the bits so that it vectorises: a double is NaN when its magnitude
  // bits exceed those of infinity, i.e. when inf_bits - (bits & ~sign) is negative.
  constexpr std::uint64_t kMagnitude = 0x7fffffffffffffffULL, kInf = 0x7ff0000000000000ULL;
  std::uint64_t nan_bits = 0;
  for (int i = 0; i < n; ++i) nan_bits |= kInf - (std::bit_cast<std::uint64_t>(v[i]) & kMagnitude);
  return nan_bits;
}

void Diagram::check_finite(double t, const double* signals) const {
  // One pass over all signals; only when it finds a NaN, name the first block in
  // evaluation order that left one (a downstream block fed a NaN comes later).
  if ((nan_mask(signals, n_sig_) >> 63) == 0) return;
  for (int b : order_) {
    const Block& blk = *blocks_[b];
    const int ny = (b + 1 < num_blocks() ? y_off_[b + 1] : n_sig_) - y_off_[b];
    for (int k = 0; k < ny; ++k)
      if (std::isnan(signals[y_off_[b] + k]))
        throw SimulationError("block '" + blk.name() + "' (" + blk.kind() + ") left output value " + std::to_string(k) +
                                  " NaN at t = " + std::to_string(t) + " s",
                              FailureReason::non_finite);
  }
}

}  // namespace pztsim
