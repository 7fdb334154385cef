// roadprofile._core's estimator: the C++ estimator core (the code the in-car process runs) in
// Python. Samples go in one at a time (as messages arrive), outputs come back as numbers; the
// Python wrapper roadprofile.core turns logs into numpy arrays.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "config/config_loader.hpp"
#include "core/estimator.hpp"

namespace py = pybind11;
using namespace roadprofile;

namespace {
std::array<double, 3> arr3(const py::sequence& s) {
  if (py::len(s) != 3) throw std::invalid_argument("expected 3 values");
  return {s[0].cast<double>(), s[1].cast<double>(), s[2].cast<double>()};
}
std::array<double, 4> arr4(const py::sequence& s) {
  if (py::len(s) != 4) throw std::invalid_argument("expected 4 values");
  return {s[0].cast<double>(), s[1].cast<double>(), s[2].cast<double>(), s[3].cast<double>()};
}
py::dict point_dict(const ProfilePoint& p) {
  py::dict d;
  d["utime"] = p.utime;
  d["laser_index"] = p.laser_index;
  d["distance_m"] = p.distance_m;
  d["height_m"] = p.height_m;
  d["raw_height_m"] = p.raw_height_m;
  d["body_heave_m"] = p.body_heave_m;
  d["body_pitch_rad"] = p.body_pitch_rad;
  d["valid"] = p.valid;
  return d;
}
const char* result_name(InputResult r) {
  switch (r) {
    case InputResult::kAccepted: return "accepted";
    case InputResult::kInvalid: return "invalid";
    case InputResult::kRejected: return "rejected";
    case InputResult::kLate: return "late";
  }
  return "?";
}
}  // namespace

void bind_estimator(py::module_& m) {
  py::class_<Estimator>(m, "Estimator", "The streaming road-profile estimator core.")
      .def(py::init([](const std::string& config_path, const std::string& mode) {
             SystemConfig c = load_config(config_path);
             if (!mode.empty() && !parse_estimator_mode(mode, &c.estimator.mode))
               throw ConfigError("mode must be 'kalman', 'complementary' or 'paper', got '" + mode + "'");
             return Estimator(c);
           }),
           py::arg("config_path"), py::arg("mode") = "")
      .def("add_imu", [](Estimator& e, int64_t utime, const py::sequence& accel, const py::sequence& gyro) {
             ImuSample s;
             s.utime = utime;
             s.accel_mps2 = arr3(accel);
             s.gyro_radps = arr3(gyro);
             return result_name(e.add_imu(s));
           }, py::arg("utime"), py::arg("accel_mps2"), py::arg("gyro_radps"))
      .def("add_corner_accel", [](Estimator& e, int64_t utime, const py::sequence& body, const py::sequence& wheel) {
             CornerAccelSample s;
             s.utime = utime;
             s.body_mps2 = arr4(body);
             s.wheel_mps2 = arr4(wheel);
             return result_name(e.add_corner_accel(s));
           }, py::arg("utime"), py::arg("body_mps2"), py::arg("wheel_mps2"))
      .def("add_speed", [](Estimator& e, int64_t utime, double speed, bool valid) {
             return result_name(e.add_speed({utime, speed, valid}));
           }, py::arg("utime"), py::arg("speed_mps"), py::arg("valid") = true)
      .def("add_laser", [](Estimator& e, int64_t utime, int laser_index, double distance, bool valid) {
             return result_name(e.add_laser({utime, laser_index, distance, valid}));
           }, py::arg("utime"), py::arg("laser_index"), py::arg("distance_m"), py::arg("valid") = true,
           "Its road point comes from points(), at once or when the inertial data of its instant are in")
      .def("points", [](Estimator& e) {
             // The road points that are ready, oldest first.
             py::list out;
             ProfilePoint p;
             while (e.next_point(&p)) out.append(point_dict(p));
             return out;
           })
      .def("finish", &Estimator::finish, "The input has ended: what waits is processed (then in points())")
      .def("kalman_state", [](const Estimator& e) -> py::object {
             // Mode kalman, for diagnostics: the newest step's state, its 1-sigma, the last
             // inertial update's innovations with their predicted 1-sigma, and the tyres' contact.
             if (!e.kalman()) return py::none();
             const HalfCarFilter& f = e.kalman()->filter();
             std::vector<double> x(f.x().data(), f.x().data() + HalfCarFilter::N), sigma;
             for (int i = 0; i < HalfCarFilter::N; ++i) sigma.push_back(f.sigma(i));
             py::dict d;
             d["x"] = x;
             d["sigma"] = sigma;
             d["innovations"] = std::vector<double>(f.innovations().begin(), f.innovations().end());
             d["innovation_sigmas"] = std::vector<double>(f.innovation_sigmas().begin(), f.innovation_sigmas().end());
             d["contact"] = f.contact();
             return d;
           })
      .def("preview", [](Estimator& e) {
             const Preview& p = e.preview();
             py::dict d;
             d["utime"] = p.utime;
             d["front_axle_distance_m"] = p.front_axle_distance_m;
             d["speed_mps"] = p.speed_mps;
             d["spacing_m"] = p.spacing_m;
             d["height_m"] = py::array_t<double>(static_cast<py::ssize_t>(p.height_m.size()), p.height_m.data());
             py::array_t<bool> v(static_cast<py::ssize_t>(p.valid.size()));
             for (size_t i = 0; i < p.valid.size(); ++i) v.mutable_data()[i] = p.valid[i] != 0;
             d["valid"] = v;
             return d;
           })
      .def("fault_flags", &Estimator::fault_flags, py::arg("now_utime"))
      .def_property_readonly("newest_utime", &Estimator::newest_utime)
      .def_property_readonly("gyro_bias_radps", &Estimator::gyro_bias_radps)
      .def_property_readonly("model_heave_m", [](const Estimator& e) { return e.complementary_motion().model_heave_m(); })
      .def_property_readonly("model_pitch_rad", [](const Estimator& e) { return e.complementary_motion().model_pitch_rad(); })
      .def_property_readonly("braking_gain", [](const Estimator& e) { return e.complementary_motion().braking_gain(); })
      .def_property_readonly("speed_mps", [](const Estimator& e) { return e.speed_estimator().speed_mps(); })
      .def_property_readonly("distance_m", [](const Estimator& e) { return e.speed_estimator().distance_m(); })
      .def_property_readonly("accel_bias_mps2", [](const Estimator& e) { return e.speed_estimator().accel_bias_mps2(); })
      .def_property_readonly("speed_sigma_mps", [](const Estimator& e) { return e.speed_estimator().speed_sigma_mps(); })
      .def_property_readonly("speed_wide_weight", [](const Estimator& e) { return e.speed_estimator().wide_weight(); })
      .def_property_readonly("laser_ids", [](const Estimator& e) {
        std::vector<std::string> ids;
        for (const LaserParams& l : e.config().lasers) ids.push_back(l.sensor_id);
        return ids;
      });
}
