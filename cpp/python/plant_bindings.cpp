// roadprofile._plant: the simulated plant's half-car dynamics (kept apart from the estimator core,
// so the estimator is never tested against its own code).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>

#include "plant/half_car_simulator.hpp"

namespace py = pybind11;
using namespace roadprofile;
using namespace roadprofile::plant;

namespace {

VehicleParams vehicle_from_dict(const py::dict& d) {
  VehicleParams v;
  std::pair<const char*, double*> fields[] = {
      {"body_mass_kg", &v.body_mass_kg},
      {"front_unsprung_mass_kg", &v.front_unsprung_mass_kg},
      {"rear_unsprung_mass_kg", &v.rear_unsprung_mass_kg},
      {"front_suspension_stiffness_npm", &v.front_suspension_stiffness_npm},
      {"rear_suspension_stiffness_npm", &v.rear_suspension_stiffness_npm},
      {"front_suspension_damping_nspm", &v.front_suspension_damping_nspm},
      {"rear_suspension_damping_nspm", &v.rear_suspension_damping_nspm},
      {"tyre_stiffness_npm", &v.tyre_stiffness_npm},
      {"tyre_damping_nspm", &v.tyre_damping_nspm},
      {"wheelbase_m", &v.wheelbase_m},
      {"cg_to_front_axle_m", &v.cg_to_front_axle_m},
      {"pitch_inertia_kgm2", &v.pitch_inertia_kgm2},
      {"cg_height_m", &v.cg_height_m},
  };
  size_t used = 0;
  // What the estimator knows of the car, not the car: the plant takes it when it is there.
  for (auto& [key, ptr] : {std::pair<const char*, double*>{"cg_height_sigma_m", &v.cg_height_sigma_m},
                           std::pair<const char*, double*>{"model_sigma_fraction", &v.model_sigma_fraction}}) {
    if (!d.contains(key)) continue;
    *ptr = d[key].cast<double>();
    ++used;
  }
  for (auto& [key, ptr] : fields) {
    if (!d.contains(key)) throw std::invalid_argument(std::string("vehicle key '") + key + "' is missing");
    *ptr = d[key].cast<double>();
    ++used;
  }
  if (used != d.size()) throw std::invalid_argument("vehicle dict has unknown keys");
  return v;
}

py::array_t<double> rows(const std::vector<double>& v, py::ssize_t cols) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()) / cols, cols});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

py::array_t<bool> flags(const std::vector<uint8_t>& v) {
  py::array_t<bool> a(static_cast<py::ssize_t>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) a.mutable_data()[i] = v[i] != 0;
  return a;
}

}  // namespace

PYBIND11_MODULE(_plant, m) {
  m.doc() = "Half-car plant dynamics for the simulator (exact discretisation, tyre lift-off)";
  py::class_<HalfCarSimulator>(m, "HalfCarSimulator")
      .def(py::init([](const py::dict& vehicle, double substep_s, bool lift_off, bool grade_load_transfer) {
             return HalfCarSimulator(vehicle_from_dict(vehicle), substep_s, lift_off, grade_load_transfer);
           }),
           py::arg("vehicle"), py::arg("substep_s"), py::arg("tyre_lift_off") = true,
           py::arg("grade_load_transfer") = false)
      .def("run",
           [](HalfCarSimulator& s, py::array_t<double, py::array::c_style | py::array::forcecast> in,
              int decimation) {
             if (in.ndim() != 2 || in.shape(1) != 5) throw std::invalid_argument("inputs must be [n x 5]");
             if (decimation < 1) throw std::invalid_argument("decimation must be >= 1");
             SimulatorOutput o;
             {
               py::gil_scoped_release release;
               o = s.run(in.data(), in.shape(0), decimation);
             }
             py::dict d;
             d["state"] = rows(o.state, 8);
             d["state_derivative"] = rows(o.state_derivative, 8);
             d["front_in_contact"] = flags(o.front_in_contact);
             d["rear_in_contact"] = flags(o.rear_in_contact);
             return d;
           },
           py::arg("inputs"), py::arg("decimation"))
      .def_property("state",
                    [](const HalfCarSimulator& s) {
                      py::array_t<double> a(8);
                      std::copy(s.state().data(), s.state().data() + 8, a.mutable_data());
                      return a;
                    },
                    [](HalfCarSimulator& s, py::array_t<double> a) {
                      if (a.size() != 8) throw std::invalid_argument("state has 8 entries");
                      State x;
                      for (int i = 0; i < 8; ++i) x(i) = a.at(i);
                      s.set_state(x);
                    })
      .def("system_matrix", [](const HalfCarSimulator& s) {
        py::array_t<double> a({8, 8});
        const auto& A = s.dynamics().A(ContactMode{});
        for (int r = 0; r < 8; ++r)
          for (int c = 0; c < 8; ++c) a.mutable_at(r, c) = A(r, c);
        return a;
      }, "Continuous-time A of the all-wheels-in-contact mode")
      .def_property_readonly("front_static_load_n", [](const HalfCarSimulator& s) { return s.dynamics().front_static_load_n(); })
      .def_property_readonly("rear_static_load_n", [](const HalfCarSimulator& s) { return s.dynamics().rear_static_load_n(); });
}
