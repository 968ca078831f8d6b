// Config section of the trajectory optimizer (collocation, Ipopt options, initial guess).
// Registered in common/src/config_optimizer.cpp.
#pragma once

namespace ecoflight {

struct OptimizerConfig {};

}  // namespace ecoflight
