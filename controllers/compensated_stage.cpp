#include "controllers/compensated_stage.hpp"

#include <memory>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace pztsim {

namespace {

/// u = r / k̂_p: a position command (m) turned into an amplifier input (V).
class CommandGain : public Block {
 public:
  CommandGain(std::string name, double k_p_hat) : Block(std::move(name)), k_(k_p_hat) {
    declare_input({"r", 1, "m"});
    declare_output({"u", 1, "V"});
    declare_parameter({"k_p_hat", k_, "m/V", "nominal stage gain per volt at the amplifier input"});
  }
  std::string kind() const override { return "command_gain"; }
  bool affine_between_events() const override { return true; }
  using Block::outputs;
  void outputs(double, ConstVec, ConstVec, const Inputs& u, MutVec y) const override { y[0] = u.scalar(0) / k_; }

 private:
  double k_;
};

/// Puts `compensator` (an inverse hysteresis: inputs v and vdot from `amplifier`, output u)
/// in front of drive_block.drive_port, which becomes the compensator's input "u_lin".
/// Returns the compensator's name.
std::string insert_inverse_hysteresis(Diagram& dg, std::shared_ptr<const Block> compensator,
                                      const std::string& amplifier, std::string& drive_block, std::string& drive_port) {
  std::string name = compensator->name();
  dg.add(std::move(compensator));
  dg.connect(amplifier, "v", name, "v");
  dg.connect(amplifier, "vdot", name, "vdot");
  dg.connect(name, "u", drive_block, drive_port);
  drive_block = name;
  drive_port = "u_lin";
  return name;
}

}  // namespace

CompensatedStagePorts add_compensated_stage(Diagram& dg, const CompensatedStageParams& p, const std::string& prefix) {
  CompensatedStagePorts ports;
  ports.chain = add_stage_chain(dg, p.chain, prefix);
  if (p.open_loop) {
    ports.input_block = ports.chain.input_block;
    ports.input_port = "u";
    return ports;
  }
  std::string pre = prefix;
  pre.append("pre");
  ports.precompensator = pre;
  ports.input_block = pre;
  ports.input_port = "r";
  // The amplifier command: [irc] → [inverse Bouc-Wen] → amplifier "u".
  std::string drive_block = ports.chain.input_block, drive_port = "u";
  if (p.inverse_bouc_wen && p.inverse_prandtl_ishlinskii)
    throw SimulationError("compensated stage: inverse_bouc_wen and inverse_prandtl_ishlinskii both set: give one");
  if (p.inverse_prandtl_ishlinskii) {
    std::string pic = prefix;
    pic.append("pic");
    ports.hysteresis =
        insert_inverse_hysteresis(dg, std::make_shared<PrandtlIshlinskiiCompensator>(pic, p.pi_compensator),
                                  ports.chain.amplifier, drive_block, drive_port);
  }
  if (p.inverse_bouc_wen) {
    std::string hc = prefix;
    hc.append("hc");
    ports.hysteresis = insert_inverse_hysteresis(dg, std::make_shared<HysteresisCompensator>(hc, p.hysteresis),
                                                 ports.chain.amplifier, drive_block, drive_port);
  }
  if (p.irc && p.inner_loop) {
    std::string irc = prefix;
    irc.append("irc");
    dg.add(std::make_shared<Irc>(irc, p.irc_params));
    dg.connect(ports.chain.sensor, "y_analog", irc, "y");
    dg.connect(irc, "u", drive_block, drive_port);
    drive_block = irc;
    drive_port = "u_r";
    ports.irc = irc;
  }
  if (!p.inner_loop) {
    validate(p.precompensator, "compensated stage");
    dg.add(std::make_shared<CommandGain>(pre, p.precompensator.k_p_hat));
    dg.connect(pre, "u", drive_block, drive_port);
    return ports;
  }
  PrecompensatorParams pp = p.precompensator;
  pp.limit_dir_input = true;
  pp.excess_input = true;
  dg.add(std::make_shared<Precompensator>(pre, pp));
  dg.connect(ports.chain.sensor, "y_analog", pre, "y");
  dg.connect(ports.chain.amplifier, "at_range", pre, "limited");
  dg.connect(ports.chain.amplifier, "limit_dir", pre, "limit_dir");
  dg.connect(ports.chain.amplifier, "slew_excess", pre, "excess");
  dg.connect(pre, "u", drive_block, drive_port);
  return ports;
}

}  // namespace pztsim
