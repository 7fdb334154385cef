// A kernel socket filter that lets only chosen LCM channels wake the receiving process.
//
// Why: LCM's udpm provider receives every packet sent to its multicast group and port, in a
// receive thread, and only then looks at the channel. On a bus shared with other traffic (our own
// ROAD_PROFILE and ROAD_PREVIEW come back to us through multicast loopback, 450 packets/s, and a
// test car carries many more channels) each such packet costs a thread wake-up and a recvmsg for
// nothing. A classic BPF program on the receive socket drops them in the kernel, before they are
// queued. It reads LCM's documented UDP multicast framing: a short message is the magic "LC02", a
// 32-bit sequence number, the channel name and its NUL, then the payload. Everything else (a
// fragmented "LC03" message, any other packet) passes, so LCM sees all it would have seen for
// the chosen channels.
#pragma once

#include <linux/filter.h>

#include <string>
#include <vector>

namespace roadprofile {

// The filter program: accept a short LCM message whose channel is one of `channels` exactly (and
// every packet that is not a short LCM message); drop the other short messages.
std::vector<sock_filter> lcm_channel_filter_program(std::vector<std::string> channels);

// Attaches the program to a UDP socket. Returns false (errno set) if the kernel refuses it, or
// (E2BIG) if the names do not fit in one program.
bool attach_lcm_channel_filter(int socket_fd, const std::vector<std::string>& channels);

// The sockets of this process that are bound to a multicast group (LCM's udpm receive socket).
std::vector<int> multicast_receive_sockets();

}  // namespace roadprofile
