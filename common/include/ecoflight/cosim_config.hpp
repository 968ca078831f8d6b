// Config sections of the DDS co-simulation (time model, DDS, plant, energy monitor, regulator).
// Registered in common/src/config_cosim.cpp.
#pragma once

namespace ecoflight {

struct CosimConfig {};

}  // namespace ecoflight
