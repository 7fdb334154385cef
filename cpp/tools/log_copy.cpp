// rp-log-copy IN OUT: reads every event of an LCM log and writes it to another, nothing else. The
// floor of the replay benchmark: what reading and writing the same log costs without estimation.
#include <lcm/lcm-cpp.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: rp-log-copy IN.lcmlog OUT.lcmlog\n");
    return 2;
  }
  lcm::LogFile in(argv[1], "r");
  if (!in.good()) { std::fprintf(stderr, "rp-log-copy: cannot read %s\n", argv[1]); return 2; }
  lcm::LogFile out(argv[2], "w");
  if (!out.good()) { std::fprintf(stderr, "rp-log-copy: cannot write %s\n", argv[2]); return 2; }
  while (const lcm::LogEvent* ev = in.readNextEvent()) out.writeEvent(const_cast<lcm::LogEvent*>(ev));
  return 0;
}
