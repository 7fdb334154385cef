// Outputs written whole or not at all, on a real file system and a real FIFO.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "estimator/output_file.hpp"

using namespace roadprofile;

namespace {

std::string temp_folder() {
  char t[] = "/tmp/rp_output_file_XXXXXX";
  return mkdtemp(t);
}

TEST(OutputFile, AFifosReaderSeesNoEndOfFileBeforeTheOutputIsFinished) {
  // A FIFO to another program as the output. Opening it for the check that it can be written
  // and closing it again would give its reader end-of-file at once: the reader would stop, and
  // the writer that opens it next would wait for a reader that has gone.
  const std::string fifo = temp_folder() + "/out.fifo";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // The reader is there first (non-blocking, so that the writer's open does not wait for it).
  const int reader = open(fifo.c_str(), O_RDONLY | O_NONBLOCK);
  ASSERT_GE(reader, 0);
  char byte;
  {
    OutputFile out(fifo);
    ASSERT_TRUE(out.ok()) << out.error();
    // No writer's data yet, but a writer: "try again", not end-of-file.
    errno = 0;
    EXPECT_EQ(read(reader, &byte, 1), -1);
    EXPECT_EQ(errno, EAGAIN);
    // The output itself, written through its path as the estimator's log writer does.
    EXPECT_EQ(write_text_to(out, "profile\n"), "");
    char got[16] = {};
    EXPECT_EQ(read(reader, got, sizeof got), 8);
    EXPECT_STREQ(got, "profile\n");
    EXPECT_TRUE(out.commit());
  }
  // Finished: now the reader sees the end.
  EXPECT_EQ(read(reader, &byte, 1), 0);
  close(reader);
  struct stat st;
  ASSERT_EQ(stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode)) << "the FIFO was replaced";
}

TEST(OutputFile, ARegularFileAppearsWholeOnlyOnCommit) {
  const std::string path = temp_folder() + "/out.txt";
  {
    OutputFile out(path);
    ASSERT_TRUE(out.ok()) << out.error();
    EXPECT_EQ(write_text_to(out, "whole\n"), "");
    struct stat st;
    EXPECT_NE(stat(path.c_str(), &st), 0) << "visible before commit";
    EXPECT_TRUE(out.commit());
  }
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  EXPECT_EQ(s.str(), "whole\n");
}

}  // namespace
