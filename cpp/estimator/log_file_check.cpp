#include "estimator/log_file_check.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>

namespace roadprofile {

std::string log_file_problem(const std::string& path, long* size_bytes) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return "cannot open " + path + ": " + std::strerror(errno);
  if (!S_ISREG(st.st_mode))
    return path + " is not a regular file; LCM's log reader needs one (write the log to a file first)";
  *size_bytes = static_cast<long>(st.st_size);
  return "";
}

}  // namespace roadprofile
