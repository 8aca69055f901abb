#include "models/stage_chain.hpp"

#include <memory>

namespace pztsim {

namespace {

/// y = x − x_rest: the stroke relative to rest.
class RestOffset : public Block {
 public:
  RestOffset(std::string name, double x_rest) : Block(std::move(name)), x_rest_(x_rest) {
    declare_input({"x", 1, "m"});
    declare_output({"x", 1, "m"});
    declare_parameter({"x_rest", x_rest_, "m", "stroke at rest, d V_rest - h0"});
  }
  std::string kind() const override { return "rest_offset"; }
  bool affine_between_events() const override { return true; }
  using Block::outputs;
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override { y[0] = u.scalar(0) - x_rest_; }

 private:
  double x_rest_;
};

}  // namespace

double StageChainParams::rest_stroke() const {
  if (!pi) return pzt.d * amplifier.offset - h0;
  const std::vector<double> z = initial_play_state(*pi);
  double y = pi->op.w0 * amplifier.offset;
  for (std::size_t i = 0; i < z.size(); ++i) y += pi->op.w[i] * z[i];
  return pi->d * y;
}

StageChainPorts add_stage_chain(Diagram& dg, const StageChainParams& p, const std::string& prefix) {
  auto named = [&](const char* s) {
    std::string n = prefix;
    n.append(s);
    return n;
  };
  const std::string amp = named("amp"), pzt = named("pzt"), creep = named("creep"), flex = named("flexure"),
                    sen = named("sensor");
  dg.add(std::make_shared<Amplifier>(amp, p.amplifier));
  if (p.pi)
    dg.add(std::make_shared<PrandtlIshlinskiiPzt>(pzt, *p.pi));
  else
    dg.add(std::make_shared<BoucWenPzt>(pzt, p.pzt, p.h0));
  dg.connect(amp, "v", pzt, "v");
  dg.connect(amp, "vdot", pzt, "vdot");
  std::string stroke_block = pzt, stroke_port = "x";
  if (const double x_rest = p.rest_stroke(); x_rest != 0.0) {
    const std::string rest = named("rest");
    dg.add(std::make_shared<RestOffset>(rest, x_rest));
    dg.connect(pzt, "x", rest, "x");
    stroke_block = rest;
  }
  if (p.creep) {
    dg.add(std::make_shared<Creep>(creep, *p.creep));
    dg.connect(stroke_block, stroke_port, creep, "x");
    stroke_block = creep;
    stroke_port = "y";
  }
  dg.add(std::make_shared<Flexure>(flex, p.flexure));
  dg.connect(stroke_block, stroke_port, flex, "x");
  SensorParams sp = p.sensor;
  sp.noise_input = p.sensor_noise.has_value();
  dg.add(std::make_shared<Sensor>(sen, sp));
  dg.connect(flex, "y", sen, "y");
  if (p.sensor_noise) {
    const std::string noise = named("sensor_noise");
    dg.add(std::make_shared<SensorNoise>(noise, *p.sensor_noise));
    dg.connect(noise, "n", sen, "n");
  }
  return {amp, amp, flex, sen};
}

}  // namespace pztsim
