#include "estimator/output_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

namespace roadprofile {

namespace {
std::string folder_of(const std::string& path) {
  const size_t slash = path.rfind('/');
  if (slash == std::string::npos) return ".";
  return slash == 0 ? "/" : path.substr(0, slash);
}
std::string name_of(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}
}  // namespace

OutputFile::OutputFile(std::string path) : path_(std::move(path)) {
  struct stat st;
  if (stat(path_.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
    error_ = "cannot write " + path_ + ": it is a folder";
    return;
  }
  if (stat(path_.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    // A device, a pipe or a socket (/dev/null, a FIFO to another program): written as it is. A
    // temporary file renamed over it would replace the device node with a regular file. The
    // descriptor of this check stays open until the output is finished: a FIFO whose last
    // writer closes gives its reader end-of-file, and the writer that opens it next would then
    // wait for a reader that has gone.
    held_fd_ = open(path_.c_str(), O_WRONLY);
    if (held_fd_ < 0) {
      error_ = "cannot write " + path_ + ": " + std::strerror(errno);
      return;
    }
    temp_ = path_;
    direct_ = true;
    return;
  }
  const std::string folder = folder_of(path_);
  std::string t = (folder == "." && path_.find('/') == std::string::npos ? "" : folder + "/") + "." + name_of(path_) + ".XXXXXX";
  std::vector<char> buf(t.begin(), t.end());
  buf.push_back('\0');
  const int fd = mkstemp(buf.data());
  if (fd < 0) {
    error_ = "cannot write " + path_ + ": " + std::strerror(errno);
    return;
  }
  // mkstemp makes it 0600; an output is as readable as any file the user makes.
  const mode_t mask = umask(0);
  umask(mask);
  fchmod(fd, 0666 & ~mask);
  close(fd);
  temp_ = buf.data();
}

OutputFile::~OutputFile() {
  if (held_fd_ >= 0) close(held_fd_);
  if (!committed_ && !direct_ && !temp_.empty()) unlink(temp_.c_str());
}

void OutputFile::fail(int e) {
  if (error_.empty()) error_ = "cannot write " + path_ + ": " + std::strerror(e != 0 ? e : EIO);
}

bool OutputFile::commit() {
  if (!ok() || temp_.empty()) return false;
  if (direct_) {
    if (held_fd_ >= 0 && close(held_fd_) != 0) fail(errno);
    held_fd_ = -1;
    committed_ = ok();
    return committed_;
  }
  const int fd = open(temp_.c_str(), O_RDONLY);
  if (fd < 0 || fsync(fd) != 0) fail(errno);
  if (fd >= 0) close(fd);
  if (ok() && rename(temp_.c_str(), path_.c_str()) != 0) fail(errno);
  if (!ok()) {
    unlink(temp_.c_str());
    return false;
  }
  committed_ = true;
  return true;
}

std::string write_text_to(OutputFile& out, const std::string& text) {
  if (!out.ok()) return out.error();
  FILE* f = std::fopen(out.temp_path().c_str(), "w");
  if (!f) {
    out.fail(errno);
    return out.error();
  }
  if (std::fwrite(text.data(), 1, text.size(), f) != text.size() || std::fflush(f) != 0) out.fail(errno);
  if (std::fclose(f) != 0) out.fail(errno);
  return out.ok() ? "" : out.error();
}

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  return stat(a.c_str(), &sa) == 0 && stat(b.c_str(), &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

}  // namespace roadprofile
