#include "estimator/log_file_check.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace roadprofile {

std::string log_file_problem(const std::string& path, long* size_bytes) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) return "cannot open " + path + ": " + std::strerror(errno);
  if (!S_ISREG(st.st_mode))
    return path + " is not a regular file; LCM's log reader needs one (write the log to a file first)";
  *size_bytes = static_cast<long>(st.st_size);
  if (st.st_size == 0) return path + " is empty: not an LCM log";
  // Every LCM log starts with an event's sync word, 0xEDA1DA01 (big-endian).
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return "cannot open " + path + ": " + std::strerror(errno);
  unsigned char magic[4] = {0, 0, 0, 0};
  const size_t n = std::fread(magic, 1, 4, f);
  std::fclose(f);
  if (n < 4 || magic[0] != 0xED || magic[1] != 0xA1 || magic[2] != 0xDA || magic[3] != 0x01)
    return path + " is not an LCM log (it does not start with an LCM event)";
  return "";
}

}  // namespace roadprofile
