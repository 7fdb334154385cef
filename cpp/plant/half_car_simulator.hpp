// Runs HalfCarDynamics over arrays of sub-step inputs and returns the state, its derivative and
// the contact mode at every `decimation`-th sub-step (the sensor instants). Keeps its state between
// calls, so a long drive is simulated in chunks.
#pragma once

#include <cstdint>
#include <vector>

#include "plant/half_car_dynamics.hpp"

namespace roadprofile::plant {

struct SimulatorOutput {
  // Row-major [n_out x 8].
  std::vector<double> state;
  std::vector<double> state_derivative;
  std::vector<uint8_t> front_in_contact, rear_in_contact;
};

class HalfCarSimulator {
 public:
  HalfCarSimulator(const VehicleParams& vehicle, double substep_s, bool tyre_lift_off,
                   bool grade_load_transfer = false);

  // inputs: row-major [n x 5] (z_rf, dz_rf, z_rr, dz_rr, M_x) at sub-steps k = 0..n-1 of this
  // chunk; the first row must continue the previous chunk (it is the input at the current state).
  // Outputs at sub-steps 0, d, 2d, ... < n of the chunk; the state advances to sub-step n-1.
  SimulatorOutput run(const double* inputs, int64_t n, int decimation);

  const State& state() const { return x_; }
  void set_state(const State& x) { x_ = x; }
  const HalfCarDynamics& dynamics() const { return dyn_; }

 private:
  HalfCarDynamics dyn_;
  State x_ = State::Zero();
};

}  // namespace roadprofile::plant
