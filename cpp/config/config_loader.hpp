// Loads a SystemConfig from YAML, strictly: a missing, unknown (misspelled) or mistyped key is an
// error whose message names the key and the file. The top-level `simulation` section belongs to the
// Python plant and is skipped here.
#pragma once

#include <stdexcept>
#include <string>

#include "core/params.hpp"

namespace roadprofile {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The config a command uses when given none: installed, <prefix>/share/roadprofile/config/ next to
// the executable's <prefix>/bin; in a build tree, config/ of the checkout it was built from.
std::string default_config_path();

// Throws ConfigError.
SystemConfig load_config(const std::string& path);
SystemConfig parse_config(const std::string& yaml_text, const std::string& source_name);

// Writes the config back as YAML (same keys as the loader reads). `extra_comment` lines are put at
// the top as comments. Used by the calibration tool to emit a calibrated config.
std::string to_yaml(const SystemConfig& config, const std::string& extra_comment = "");

// The resolved config as the estimator will use it: to_yaml with each value's unit (from the
// key's name: _m, _mps2, _deg, ...) as a comment. For `roadprofile-estimator --check-config`.
std::string describe_config(const SystemConfig& config);

}  // namespace roadprofile
