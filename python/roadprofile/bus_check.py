"""Checks that LCM UDP multicast works on this host (publish and receive one message).

Exit 0 when it does; otherwise prints what is wrong and how to fix it, and exits 1.
"""

import sys


def main() -> int:
    import lcm

    from roadprofile.lcm_util import isolated_url

    url = isolated_url()
    try:
        lc = lcm.LCM(url)
    except Exception as exc:  # the lcm module raises RuntimeError on a failed udpm set-up
        print(f"LCM cannot open {url}: {exc}.\n"
              "  Multicast on loopback is probably not routed. Fix (as root):\n"
              "    ip route add 224.0.0.0/4 dev lo\n"
              "  or use memq:// or another LCM URL with --lcm-url.", file=sys.stderr)
        return 1
    got = []
    lc.subscribe("RP_BUS_CHECK", lambda ch, data: got.append(data))
    try:
        lc.publish("RP_BUS_CHECK", b"ping")
    except Exception as exc:
        print(f"LCM cannot publish on {url}: {exc}. If it says 'No route': as root, "
              "ip route add 224.0.0.0/4 dev lo", file=sys.stderr)
        return 1
    for _ in range(20):
        if got:
            return 0
        lc.handle_timeout(100)
    print(f"LCM published on {url} but received nothing back within 2 s: multicast loopback is "
          "blocked (firewall?). Fix (as root): ip route add 224.0.0.0/4 dev lo", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
