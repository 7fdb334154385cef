// Changes one value in a config's YAML text and nothing else: its comments, the order of its keys
// and the sections the loader skips (simulation) stay as they were. The calibration tool writes
// its calibrated config this way.
#pragma once

#include <string>

namespace roadprofile {

// Sets `key` in the top-level `section` to `value` (YAML text). With item_id, the key is in the
// item of that section's list whose sensor_id is item_id (lasers). Throws ConfigError when the
// section, the item or the key is not in the text.
// A number as a calibrated config writes it: 8 significant digits, enough that it reads back
// to well within any solved value's sigma.
std::string yaml_number(double x);

std::string set_yaml_value(const std::string& text, const std::string& section, const std::string& item_id,
                           const std::string& key, const std::string& value);

}  // namespace roadprofile
