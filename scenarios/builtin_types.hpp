#pragma once
/// \file
/// The pieces of the built-in plant and controller types that the registry's tables
/// (registry.cpp) name: their factories (block_factories.cpp) and designs
/// (runner.cpp). Their schemas are the visit functions of scenario.hpp.

#include "controllers/nsc_design.hpp"
#include "core/diagram.hpp"
#include "scenarios/block_factories.hpp"
#include "scenarios/scenario.hpp"

namespace pztsim::scenario {

class ControllerLoop;

// Plants (block_factories.cpp).
PlantPorts build_model35_plant(const Scenario& s, Diagram& dg, bool amplifier_input);
PlantPorts build_plant1_plant(const Scenario& s, Diagram& dg, bool amplifier_input);
PlantPorts build_stage_chain_plant(const Scenario& s, Diagram& dg, bool amplifier_input);
PlantPorts build_state_space_plant(const Scenario& s, Diagram& dg, bool amplifier_input);
PlantPorts build_transfer_function_plant(const Scenario& s, Diagram& dg, bool amplifier_input);

// Controllers (block_factories.cpp).
void build_nsc_loop(ControllerLoop& loop);
void build_lq_loop(ControllerLoop& loop);
void build_pid_loop(ControllerLoop& loop);
void build_pid_aw_loop(ControllerLoop& loop);
void build_open_loop(ControllerLoop& loop);

// Designs (runner.cpp): nsc with its interim levels and switching, lq level 0 only.
nsc::Design nsc_design(const Scenario& s, const ControllerSpec& c, const CaseSpec& k);
nsc::Design lq_design(const Scenario& s, const ControllerSpec& c, const CaseSpec& k);

}  // namespace pztsim::scenario
