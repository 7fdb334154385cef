#include "estimator/channel_socket_filter.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>

namespace roadprofile {

namespace {
// On a UDP socket the filter sees the packet from its UDP header (8 bytes) on.
constexpr uint32_t kPayloadOffset = 8;
constexpr uint32_t kShortMagic = 0x4c433032;  // "LC02"
// The channel name follows the magic and the sequence number.
constexpr uint32_t kChannelOffset = kPayloadOffset + 8;
constexpr uint32_t kAccept = 0xffffffffu;  // keep the whole packet
constexpr size_t kMaxJump = 255;           // classic BPF's conditional jumps are 8 bits

sock_filter stmt(uint16_t code, uint32_t k) { return sock_filter{code, 0, 0, k}; }
sock_filter jeq(uint32_t k, size_t jf) {
  return sock_filter{static_cast<uint16_t>(BPF_JMP | BPF_JEQ | BPF_K), 0, static_cast<uint8_t>(jf), k};
}

// One channel's test: compares the name and its NUL, 4, 2 or 1 bytes at a time (classic BPF
// loads are big-endian), then accepts; a mismatch jumps past the block to the next channel's.
std::vector<sock_filter> channel_block(const std::string& name) {
  std::string bytes = name;
  bytes.push_back('\0');
  struct Load { uint16_t size; uint32_t offset, value; };
  std::vector<Load> loads;
  for (size_t i = 0; i < bytes.size();) {
    const size_t left = bytes.size() - i;
    const size_t n = left >= 4 ? 4 : left >= 2 ? 2 : 1;
    uint32_t v = 0;
    for (size_t j = 0; j < n; ++j) v = (v << 8) | static_cast<uint8_t>(bytes[i + j]);
    loads.push_back({static_cast<uint16_t>(n == 4 ? BPF_W : n == 2 ? BPF_H : BPF_B),
                     kChannelOffset + static_cast<uint32_t>(i), v});
    i += n;
  }
  std::vector<sock_filter> block;
  for (size_t j = 0; j < loads.size(); ++j) {
    block.push_back(stmt(static_cast<uint16_t>(BPF_LD | loads[j].size | BPF_ABS), loads[j].offset));
    block.push_back(jeq(loads[j].value, (loads.size() - 1 - j) * 2 + 1));
  }
  block.push_back(stmt(BPF_RET | BPF_K, kAccept));
  return block;
}
}  // namespace

std::vector<sock_filter> lcm_channel_filter_program(std::vector<std::string> channels) {
  // Shorter names first: a load past the end of a packet ends the program with "drop", and a
  // packet is always long enough for the names shorter than its own.
  std::sort(channels.begin(), channels.end(),
            [](const std::string& a, const std::string& b) { return a.size() < b.size(); });
  std::vector<sock_filter> body;
  for (const std::string& c : channels) {
    const std::vector<sock_filter> b = channel_block(c);
    body.insert(body.end(), b.begin(), b.end());
  }
  if (body.size() + 1 > kMaxJump) return {};  // too long to jump over: no filter
  std::vector<sock_filter> prog;
  prog.push_back(stmt(BPF_LD | BPF_W | BPF_ABS, kPayloadOffset));
  prog.push_back(jeq(kShortMagic, body.size() + 1));  // not a short LCM message: accept
  prog.insert(prog.end(), body.begin(), body.end());
  prog.push_back(stmt(BPF_RET | BPF_K, 0));  // a short message on another channel: drop
  prog.push_back(stmt(BPF_RET | BPF_K, kAccept));
  return prog;
}

bool attach_lcm_channel_filter(int socket_fd, const std::vector<std::string>& channels) {
  std::vector<sock_filter> prog = lcm_channel_filter_program(channels);
  if (prog.empty()) {
    errno = E2BIG;  // too many or too long names for one classic BPF program
    return false;
  }
  sock_fprog fprog{static_cast<unsigned short>(prog.size()), prog.data()};
  return setsockopt(socket_fd, SOL_SOCKET, SO_ATTACH_FILTER, &fprog, sizeof(fprog)) == 0;
}

std::vector<int> multicast_receive_sockets() {
  std::vector<int> out;
  DIR* dir = opendir("/proc/self/fd");
  if (!dir) return out;
  const int own = dirfd(dir);
  while (const dirent* e = readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end || fd == own) continue;
    int type = 0;
    socklen_t len = sizeof(type);
    if (getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_TYPE, &type, &len) != 0 || type != SOCK_DGRAM) continue;
    sockaddr_in addr{};
    len = sizeof(addr);
    if (getsockname(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&addr), &len) != 0 ||
        addr.sin_family != AF_INET || !IN_MULTICAST(ntohl(addr.sin_addr.s_addr)))
      continue;
    out.push_back(static_cast<int>(fd));
  }
  closedir(dir);
  return out;
}

}  // namespace roadprofile
