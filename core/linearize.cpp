#include "core/linearize.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace pztsim {

std::complex<double> LinearModel::response(double omega) const {
  const auto n = A.rows();
  const std::complex<double> s(0.0, omega);
  if (n == 0) return D(0, 0);
  Eigen::MatrixXcd M = -A.cast<std::complex<double>>();
  M.diagonal().array() += s;
  const Eigen::VectorXcd w = M.partialPivLu().solve(B.col(0).cast<std::complex<double>>());
  return (C.row(0).cast<std::complex<double>>() * w)(0) + D(0, 0);
}

namespace {

/// ẋ and y for state x and input value u, with the discrete state of ctx.
class Evaluator {
 public:
  Evaluator(const Diagram& dg, const Context& ctx, SignalRef in, SignalRef out)
      : dg_(dg), ctx_(ctx), in_(in), out_(out), signals_(dg.num_signals()) {
    for (int b : dg_.order()) {
      const int lo = dg_.output_offset(b);
      const int hi = lo + static_cast<int>(width_of(b));
      if (in_.offset >= lo && in_.offset < hi) owner_ = b;
    }
    if (owner_ < 0) throw SimulationError("linearize: the input signal belongs to no block");
  }

  void eval(const std::vector<double>& x, double u, std::vector<double>& xdot, double& y) {
    // Evaluate block by block, replacing the input signal right after its owner.
    for (int b : dg_.order()) {
      const Block& blk = dg_.block(b);
      MutVec ys(signals_.data() + dg_.output_offset(b), width_of(b));
      blk.outputs(ctx_.t, dg_.x_of(b, x.data()), dg_.d_of(b, ctx_.d.data()), dg_.inputs_of(b, signals_.data()), ys);
      if (b == owner_) signals_[in_.offset] = u;
    }
    xdot.assign(x.size(), 0.0);
    for (int b : dg_.order()) {
      const Block& blk = dg_.block(b);
      const auto nx = blk.states().size();
      if (nx == 0) continue;
      blk.derivatives(ctx_.t, dg_.x_of(b, x.data()), dg_.d_of(b, ctx_.d.data()), dg_.inputs_of(b, signals_.data()),
                      MutVec(xdot.data() + dg_.state_offset(b), nx));
    }
    y = signals_[out_.offset];
  }

  /// The operating value of u: one evaluation without the override.
  double nominal_input() {
    for (int b : dg_.order()) {
      const Block& blk = dg_.block(b);
      MutVec ys(signals_.data() + dg_.output_offset(b), width_of(b));
      blk.outputs(ctx_.t, dg_.x_of(b, ctx_.x.data()), dg_.d_of(b, ctx_.d.data()), dg_.inputs_of(b, signals_.data()),
                  ys);
    }
    return signals_[in_.offset];
  }

 private:
  std::size_t width_of(int b) const {
    std::size_t w = 0;
    for (const auto& p : dg_.block(b).outputs()) w += static_cast<std::size_t>(p.width);
    return w;
  }
  const Diagram& dg_;
  const Context& ctx_;
  SignalRef in_, out_;
  std::vector<double> signals_;
  int owner_ = -1;
};

}  // namespace

LinearModel linearize(const Diagram& dg, const Context& ctx, const SignalRef& input, const SignalRef& output,
                      const LinearizeOptions& opt) {
  if (!dg.finalized()) throw SimulationError("linearize: the diagram is not finalized");
  if (input.width != 1 || output.width != 1)
    throw SimulationError("linearize: input and output must be signals of width 1");
  if (static_cast<int>(ctx.x.size()) != dg.num_states() || static_cast<int>(ctx.d.size()) != dg.num_discrete())
    throw SimulationError("linearize: the context does not match the diagram");
  const int n = dg.num_states();
  Evaluator ev(dg, ctx, input, output);
  const double u0 = ev.nominal_input();
  std::vector<double> typical(static_cast<std::size_t>(n), 1.0);
  LinearModel m;
  for (int b = 0; b < dg.num_blocks(); ++b) {
    const auto& st = dg.block(b).states();
    for (std::size_t i = 0; i < st.size(); ++i) {
      typical[static_cast<std::size_t>(dg.state_offset(b)) + i] = st[i].typical;
      m.state_names.push_back(dg.block(b).name() + "." + st[i].name);
    }
  }
  m.A.resize(n, n);
  m.B.resize(n, 1);
  m.C.resize(1, n);
  m.D.resize(1, 1);
  std::vector<double> xp, xm, fp, fm;
  double yp = 0, ym = 0;
  for (int j = 0; j < n; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    const double h = opt.relative_step * std::max(std::abs(ctx.x[uj]), typical[uj]);
    xp = ctx.x;
    xm = ctx.x;
    xp[uj] += h;
    xm[uj] -= h;
    ev.eval(xp, u0, fp, yp);
    ev.eval(xm, u0, fm, ym);
    for (int i = 0; i < n; ++i)
      m.A(i, j) = (fp[static_cast<std::size_t>(i)] - fm[static_cast<std::size_t>(i)]) / (2 * h);
    m.C(0, j) = (yp - ym) / (2 * h);
  }
  const double hu = opt.relative_step * std::max(std::abs(u0), opt.input_typical);
  ev.eval(ctx.x, u0 + hu, fp, yp);
  ev.eval(ctx.x, u0 - hu, fm, ym);
  for (int i = 0; i < n; ++i)
    m.B(i, 0) = (fp[static_cast<std::size_t>(i)] - fm[static_cast<std::size_t>(i)]) / (2 * hu);
  m.D(0, 0) = (yp - ym) / (2 * hu);
  if (!m.A.allFinite() || !m.B.allFinite() || !m.C.allFinite() || !m.D.allFinite())
    throw SimulationError("linearize: a derivative is not finite at the operating point");
  return m;
}

}  // namespace pztsim
