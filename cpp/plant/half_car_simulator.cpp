#include "plant/half_car_simulator.hpp"

namespace roadprofile::plant {

HalfCarSimulator::HalfCarSimulator(const VehicleParams& vehicle, double substep_s, bool lift_off,
                                   bool grade_load_transfer)
    : dyn_(vehicle, substep_s, lift_off, grade_load_transfer) {}

SimulatorOutput HalfCarSimulator::run(const double* in, int64_t n, int decimation) {
  SimulatorOutput out;
  const int64_t n_out = n > 0 ? (n - 1) / decimation + 1 : 0;
  out.state.reserve(n_out * 8);
  out.state_derivative.reserve(n_out * 8);
  auto input = [in](int64_t k) {
    Input u;
    u << in[k * 5 + 0], in[k * 5 + 1], in[k * 5 + 2], in[k * 5 + 3], in[k * 5 + 4], 1.0;
    return u;
  };
  Input u0 = input(0);
  for (int64_t k = 0; k < n; ++k) {
    const ContactMode mode = dyn_.contact_mode(x_, u0);
    if (k % decimation == 0) {
      const State dx = dyn_.derivative(x_, u0, mode);
      out.state.insert(out.state.end(), x_.data(), x_.data() + 8);
      out.state_derivative.insert(out.state_derivative.end(), dx.data(), dx.data() + 8);
      out.front_in_contact.push_back(mode.front_in_contact);
      out.rear_in_contact.push_back(mode.rear_in_contact);
    }
    if (k + 1 < n) {
      const Input u1 = input(k + 1);
      x_ = dyn_.step(x_, u0, u1, mode);
      u0 = u1;
    }
  }
  return out;
}

}  // namespace roadprofile::plant
