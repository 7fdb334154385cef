// Outputs that are complete or absent: each is written to a temporary file beside its final name
// and renamed over it only once everything is written and synced. A failed run (a full disk, no
// permission, a bad input found half-way) leaves the old file as it was and no partial file under
// the final name. Used by the estimator's replay and by the calibration tool. An existing output
// that is not a regular file (/dev/null, a FIFO) is written in place.
#pragma once

#include <string>

namespace roadprofile {

class OutputFile {
 public:
  // Creates the temporary file ("DIR/.NAME.XXXXXX", in the final file's folder so that the
  // rename is atomic). On failure ok() is false and error() says why in one line.
  explicit OutputFile(std::string path);
  ~OutputFile();  // removes the temporary file unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return temp_; }
  // Records a write error on the temporary file (errno at the time of the call).
  void fail(int errno_value);
  // Syncs the temporary file and renames it to the final name; false (with error()) on any
  // failure, and then the temporary file is removed.
  bool commit();

 private:
  std::string path_, temp_, error_;
  bool committed_ = false;
  bool direct_ = false;  // not a regular file (/dev/null, a FIFO): written in place, not renamed
  int held_fd_ = -1;     // a direct output's descriptor, open until commit (see the constructor)
};

// Writes text into out's temporary file (not committed); "" on success, else the one-line reason.
std::string write_text_to(OutputFile& out, const std::string& text);

// True when both paths name the same existing file (also through links).
bool same_file(const std::string& a, const std::string& b);

}  // namespace roadprofile
