#include "config/yaml_edit.hpp"

#include <cstdio>
#include <sstream>
#include <vector>

#include "config/config_loader.hpp"

namespace roadprofile {

namespace {
size_t indent_of(const std::string& line) {
  const size_t i = line.find_first_not_of(' ');
  return i == std::string::npos ? line.size() : i;
}
bool blank_or_comment(const std::string& line) {
  const size_t i = line.find_first_not_of(' ');
  return i == std::string::npos || line[i] == '#';
}
// "  key: value  # comment" -> is it `key`, and where does the value start and end?
bool key_line(const std::string& line, const std::string& key, size_t* value_begin, size_t* value_end) {
  size_t i = indent_of(line);
  if (line.compare(i, 2, "- ") == 0) i += 2;
  if (line.compare(i, key.size(), key) != 0 || line.size() <= i + key.size() || line[i + key.size()] != ':') return false;
  size_t b = i + key.size() + 1;
  while (b < line.size() && line[b] == ' ') ++b;
  size_t e = line.find(" #", b);
  if (e == std::string::npos) e = line.size();
  while (e > b && line[e - 1] == ' ') --e;
  *value_begin = b;
  *value_end = e;
  return true;
}
}  // namespace

std::string yaml_number(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.8g", x);
  return std::string(b);
}

std::string set_yaml_value(const std::string& text, const std::string& section, const std::string& item_id,
                           const std::string& key, const std::string& value) {
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  const std::string where = section + (item_id.empty() ? "" : "[" + item_id + "]") + "." + key;
  // The section: from "section:" at indent 0 to the next key at indent 0.
  size_t begin = lines.size(), end = lines.size();
  for (size_t i = 0; i < lines.size(); ++i) {
    if (begin == lines.size()) {
      if (lines[i].compare(0, section.size() + 1, section + ":") == 0) begin = i + 1;
    } else if (!blank_or_comment(lines[i]) && indent_of(lines[i]) == 0) {
      end = i;
      break;
    }
  }
  if (begin == lines.size()) throw ConfigError("cannot set " + where + ": no section " + section + " in the config");
  if (!item_id.empty()) {
    // The list item whose sensor_id is item_id: from its "- " line to the next at that indent.
    size_t item_begin = end, item_end = end, item_indent = 0;
    for (size_t i = begin; i < end; ++i) {
      if (blank_or_comment(lines[i])) continue;
      const size_t ind = indent_of(lines[i]);
      const bool starts_item = lines[i].compare(ind, 2, "- ") == 0;
      if (item_begin != end && starts_item && ind == item_indent) { item_end = i; break; }
      size_t b, e;
      if (item_begin == end && key_line(lines[i], "sensor_id", &b, &e) && lines[i].substr(b, e - b) == item_id) {
        // Back to the "- " line of this item.
        size_t s = i;
        while (s > begin && lines[s].compare(indent_of(lines[s]), 2, "- ") != 0) --s;
        item_begin = s;
        item_indent = indent_of(lines[s]);
      }
    }
    if (item_begin == end) throw ConfigError("cannot set " + where + ": no item with sensor_id " + item_id);
    begin = item_begin;
    end = item_end;
  }
  for (size_t i = begin; i < end; ++i) {
    size_t b, e;
    if (blank_or_comment(lines[i]) || !key_line(lines[i], key, &b, &e)) continue;
    std::string v = value;
    // Keep a trailing comment where it was: pad or trim the spaces before it.
    std::string rest = lines[i].substr(e);
    if (!rest.empty() && rest.find('#') != std::string::npos) {
      const size_t hash = rest.find('#');
      const long pad = static_cast<long>(hash) - static_cast<long>(v.size() - (e - b));
      rest = std::string(static_cast<size_t>(std::max(1L, pad)), ' ') + rest.substr(hash);
    }
    lines[i] = lines[i].substr(0, b) + v + rest;
    std::string out;
    for (const std::string& l : lines) out += l + "\n";
    return out;
  }
  throw ConfigError("cannot set " + where + ": no key " + key + " there");
}

}  // namespace roadprofile
