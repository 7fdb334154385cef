// roadprofile._core: Python bindings of the C++ core (the same code the in-car process runs).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <yaml-cpp/yaml.h>

#include "config/config_loader.hpp"
#include "core/roughness/iri.hpp"

namespace py = pybind11;
using namespace roadprofile;

namespace {

// YAML -> Python objects, so that the Python tools read the config with the same parser.
py::object yaml_to_py(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      py::dict d;
      for (const auto& kv : n) d[py::str(kv.first.as<std::string>())] = yaml_to_py(kv.second);
      return d;
    }
    case YAML::NodeType::Sequence: {
      py::list l;
      for (const auto& v : n) l.append(yaml_to_py(v));
      return l;
    }
    case YAML::NodeType::Scalar: {
      const std::string s = n.Scalar();
      if (n.Tag() == "!") return py::str(s);  // quoted scalar
      bool b;
      if (YAML::convert<bool>::decode(n, b) && s != "0" && s != "1") return py::bool_(b);
      try {
        size_t pos = 0;
        long long i = std::stoll(s, &pos);
        if (pos == s.size()) return py::int_(i);
      } catch (...) {}
      try {
        size_t pos = 0;
        double d = std::stod(s, &pos);
        if (pos == s.size()) return py::float_(d);
      } catch (...) {}
      return py::str(s);
    }
    default:
      return py::none();
  }
}

}  // namespace


void bind_estimator(py::module_& m);

PYBIND11_MODULE(_core, m) {
  m.doc() = "roadprofile C++ core: config loader and estimator core";
  m.attr("__version__") = RP_VERSION;  // python/pyproject.toml, through CMake
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  m.def("read_yaml", [](const std::string& path) {
    try {
      return yaml_to_py(YAML::LoadFile(path));
    } catch (const YAML::BadFile&) {
      throw ConfigError(path + ": cannot open file");
    } catch (const YAML::Exception& e) {
      throw ConfigError(path + ": not valid YAML: " + e.what());
    }
  }, "Parse a YAML file into dicts/lists/scalars (no validation).");
  m.def("validate_config", [](const std::string& path) { load_config(path); },
        "Load a config strictly; raises ConfigError naming the key and the file.");
  m.def("config_to_yaml", [](const std::string& path) { return to_yaml(load_config(path)); });
  m.def("iri_rectified_slopes",
        [](py::array_t<double, py::array::c_style | py::array::forcecast> heights_m, double spacing_m) {
          std::vector<double> r;
          {
            py::gil_scoped_release release;
            try {
              r = iri_rectified_slopes(heights_m.data(), static_cast<size_t>(heights_m.size()), spacing_m);
            } catch (const std::invalid_argument& e) {
              throw py::value_error(e.what());
            }
          }
          return py::array_t<double>(static_cast<py::ssize_t>(r.size()), r.data());
        },
        py::arg("heights_m"), py::arg("spacing_m"),
        "IRI (ASTM E1926, core/roughness/iri.hpp): |z_s' - z_u'| of the golden car at each step of a\n"
        "profile at a uniform spacing (m/m); step i is the 250 mm base from sample i. The IRI of a\n"
        "stretch is their mean (x 1000: m/km).");
  bind_estimator(m);
}
