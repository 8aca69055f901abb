#include "models/stage_chain.hpp"

#include <memory>

namespace pztsim {

StageChainPorts add_stage_chain(Diagram& dg, const StageChainParams& p, const std::string& prefix) {
  auto named = [&](const char* s) {
    std::string n = prefix;
    n.append(s);
    return n;
  };
  const std::string amp = named("amp"), pzt = named("pzt"), creep = named("creep"), flex = named("flexure"),
                    sen = named("sensor");
  dg.add(std::make_shared<Amplifier>(amp, p.amplifier));
  dg.add(std::make_shared<BoucWenPzt>(pzt, p.pzt));
  dg.connect(amp, "v", pzt, "v");
  dg.connect(amp, "vdot", pzt, "vdot");
  std::string stroke_block = pzt, stroke_port = "x";
  if (p.creep) {
    dg.add(std::make_shared<Creep>(creep, *p.creep));
    dg.connect(pzt, "x", creep, "x");
    stroke_block = creep;
    stroke_port = "y";
  }
  dg.add(std::make_shared<Flexure>(flex, p.flexure));
  dg.connect(stroke_block, stroke_port, flex, "x");
  dg.add(std::make_shared<Sensor>(sen, p.sensor));
  dg.connect(flex, "y", sen, "y");
  return {amp, amp, flex, sen};
}

}  // namespace pztsim
