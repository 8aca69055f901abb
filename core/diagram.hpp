#pragma once
/// \file
/// A diagram wires blocks together, e.g. reference → controller → saturation → plant
/// → sensor → controller. After finalize() it is immutable: the simulator evaluates
/// it on a Context and never changes it, so one Diagram serves many worker threads.
///
/// finalize() checks that every input port is connected (an error names the block
/// and port), that connected widths agree, and that there is no algebraic loop: a
/// cycle of direct-feedthrough connections is reported with the blocks involved.
/// Outputs are evaluated in a topological order of the feedthrough graph; ties are
/// broken by the order in which blocks were added, so the order is deterministic.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/block.hpp"

namespace pztsim {

/// All mutable state of one simulation. A plain value: copying it forks a run.
struct Context {
  double t = 0.0;
  std::vector<double> x;        ///< continuous states of all blocks, concatenated
  std::vector<double> d;        ///< discrete states of all blocks, concatenated
  std::vector<double> signals;  ///< output port values of all blocks, concatenated
};

/// Where one block's states, discrete states, outputs, guards and inputs live, flat:
/// what an evaluation needs per block without following the block's declarations.
/// Indices only (and the block, which the diagram's copies share), so a copied
/// Diagram's slots stay valid.
struct BlockSlot {
  const Block* block = nullptr;
  int index = -1;  ///< the block's index in the diagram
  int x_off = 0, nx = 0, d_off = 0, nd = 0, y_off = 0, ny = 0, g_off = 0, ng = 0;
  int in_pos = 0, n_in = 0;  ///< the block's input offsets and widths in the diagram's flat list
};

/// Where a signal (one output port) lives in Context::signals.
struct SignalRef {
  int offset = -1;
  int width = 0;
};

class Diagram {
 public:
  /// Adds a block; names must be unique. Returns its index.
  int add(std::shared_ptr<const Block> block);
  void connect(const std::string& from_block, const std::string& output, const std::string& to_block,
               const std::string& input);
  /// Validates and lays out the diagram. Throws SimulationError.
  void finalize();

  int num_blocks() const { return static_cast<int>(blocks_.size()); }
  const Block& block(int i) const { return *blocks_[i]; }
  int block_index(const std::string& name) const;
  /// Blocks in evaluation order.
  const std::vector<int>& order() const { return order_; }
  /// The layout of every block, in evaluation order (after finalize()).
  const std::vector<BlockSlot>& slots() const { return slots_; }
  /// Those with continuous states, and those with guards, in evaluation order.
  const std::vector<BlockSlot>& state_slots() const { return state_slots_; }
  const std::vector<BlockSlot>& guard_slots() const { return guard_slots_; }

  int num_states() const { return n_x_; }
  int num_discrete() const { return n_d_; }
  int num_signals() const { return n_sig_; }
  int num_guards() const { return n_g_; }
  int state_offset(int b) const { return x_off_[b]; }
  int discrete_offset(int b) const { return d_off_[b]; }
  int guard_offset(int b) const { return g_off_[b]; }
  int output_offset(int b) const { return y_off_[b]; }

  SignalRef signal(const std::string& block, const std::string& output) const;
  /// Offset of a named continuous state of a block in Context::x.
  int state_index(const std::string& block, const std::string& state) const;
  int discrete_index(const std::string& block, const std::string& name) const;

  /// The initial context: declared initial states, t = 0, signals NaN until evaluated.
  Context make_context() const;

  /// Inputs view of block b over a signal buffer.
  Inputs inputs_of(int b, const double* signals) const {
    const auto& in = in_off_[b];
    return Inputs(signals, in.data(), in_w_[b].data(), static_cast<int>(in.size()));
  }
  /// Inputs view of a slot's block over a signal buffer.
  Inputs inputs_of(const BlockSlot& s, const double* signals) const {
    return Inputs(signals, in_flat_off_.data() + s.in_pos, in_flat_w_.data() + s.in_pos, s.n_in);
  }
  ConstVec x_of(int b, const double* x) const { return {x + x_off_[b], blocks_[b]->states().size()}; }
  ConstVec d_of(int b, const double* d) const { return {d + d_off_[b], blocks_[b]->discrete_states().size()}; }

  /// Evaluates every output in order. Outputs are first filled with NaN, so a block
  /// that forgets one is caught by the NaN check that follows.
  void evaluate(double t, const double* x, const double* d, double* signals) const;
  void evaluate(Context& ctx) const { evaluate(ctx.t, ctx.x.data(), ctx.d.data(), ctx.signals.data()); }
  /// The same evaluation between events, on `signals` that hold a complete evaluate()
  /// at bitwise the same d (any t, x): only the live blocks are recomputed (first
  /// filled with NaN, as by evaluate()). A block that is not live holds outputs that
  /// are a function of d alone (Block::outputs_held_between_events(), and every input
  /// it reads comes from such a block), so they are those evaluate() would write, bit
  /// for bit, and the live blocks, in the same order, see the same inputs: the result
  /// is bitwise that of evaluate(t, x, d, signals).
  void evaluate_live(double t, const double* x, const double* d, double* signals) const;

  /// The evaluation after a handler changed block b's x or d alone, on `signals` that
  /// hold a complete evaluate() at bitwise the same t and every other block's x and d:
  /// recomputes b and the blocks after it in evaluation order (first filled with NaN).
  /// A block before b reads only its own t, x, d and the outputs of blocks before it
  /// (those after it read NaN in evaluate()), none of which changed, so its outputs
  /// are those evaluate() would write: the result is bitwise that of evaluate().
  void evaluate_from(int b, double t, const double* x, const double* d, double* signals) const;
  void evaluate_from(int b, Context& ctx) const {
    evaluate_from(b, ctx.t, ctx.x.data(), ctx.d.data(), ctx.signals.data());
  }

  /// Block b must be recomputed between events: its outputs are not declared held
  /// (Block::outputs_held_between_events()), or it reads an input (Block::
  /// outputs_read_input()) from a live block. The least set closed under that rule.
  bool live(int b) const { return live_[b] != 0; }
  /// The live blocks' slots, in evaluation order.
  const std::vector<BlockSlot>& live_slots() const { return live_slots_; }

  bool finalized() const { return finalized_; }

 private:
  /// One block's outputs() on the flat layout.
  void evaluate_slot(const BlockSlot& s, double t, const double* x, const double* d, double* signals) const;
  /// Throws SimulationError naming the first block in evaluation order that left a NaN.
  void check_finite(double t, const double* signals) const;
  /// Sign bit set when one of v[0..n) is NaN.
  static std::uint64_t nan_mask(const double* v, int n);

  struct Connection {
    int from, out, to, in;
  };
  std::vector<std::shared_ptr<const Block>> blocks_;
  std::vector<Connection> connections_;
  std::vector<int> order_;
  std::vector<int> x_off_, d_off_, g_off_, y_off_;
  std::vector<std::vector<int>> in_off_, in_w_;
  std::vector<BlockSlot> slots_, state_slots_, guard_slots_, live_slots_;
  std::vector<char> live_;                    ///< per block (insertion index): live(b)
  std::vector<int> slot_pos_;                 ///< per block (insertion index): its place in slots_
  std::vector<SignalRef> live_ranges_;        ///< the live blocks' outputs in Context::signals, merged
  std::vector<int> in_flat_off_, in_flat_w_;  ///< every block's input offsets and widths, concatenated
  int n_x_ = 0, n_d_ = 0, n_sig_ = 0, n_g_ = 0;
  bool finalized_ = false;
};

}  // namespace pztsim
