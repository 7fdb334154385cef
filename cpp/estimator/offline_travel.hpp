// Offline mode's first pass: a whole log through the estimator, recording what its speed filter
// sees, then smoothed (core/speed_smoother.hpp). The second pass is an ordinary replay with
// Estimator::use_travel(&track).
#pragma once

#include <string>

#include "core/params.hpp"
#include "core/speed_smoother.hpp"

namespace roadprofile {

// Throws std::runtime_error when the log cannot be opened. A damaged log is read up to the damage.
TravelTrack smoothed_travel(const SystemConfig& config, const std::string& log_path);

}  // namespace roadprofile
