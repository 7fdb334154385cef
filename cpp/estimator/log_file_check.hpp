// The check before LCM's log reader opens a log (replay, offline, calibration).
#pragma once

#include <string>

namespace roadprofile {

// "" if `path` is a regular file (its size in *size_bytes), else what is wrong, naming the path:
// it cannot be opened, or it is not a regular file. Why the second: LCM's log reader seeks back
// after each event; on a pipe that fails and it loses every other event without an error.
std::string log_file_problem(const std::string& path, long* size_bytes);

}  // namespace roadprofile
