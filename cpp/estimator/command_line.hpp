// What the C++ commands share of their command line (issue #22, one flag language): --version from
// the project's one version, and a usage error in one line with exit 2.
#pragma once

#include <CLI/CLI.hpp>

#include <iostream>
#include <string>

namespace roadprofile {

inline void add_version(CLI::App& app, const std::string& prog) {
  app.set_version_flag("--version", prog + " " + RP_VERSION);
}

// Parses; false when the command must exit with *code (after --help or --version: 0; a usage
// error, said in one line: 2).
inline bool parse_command_line(CLI::App& app, int argc, char** argv, const std::string& prog, int* code) {
  try {
    app.parse(argc, argv);
    return true;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      *code = app.exit(e);
    } else {
      std::cerr << prog << ": " << e.what() << " (see --help)\n";
      *code = 2;
    }
    return false;
  }
}

}  // namespace roadprofile
