#!/usr/bin/env python3
"""How late a periodic 20 ms wake-up comes in this environment, with nothing
else running: the floor under every real-time run on vcan here.

  scripts/with-vcan chrt -f 90 /usr/bin/python3 tests/availability/guest_timer_probe.py 240

Measured in the user-mode-linux guest on this machine (quiet host, 240 s):
p50 0.20 ms, p99 0.60 ms, p99.9 15.4 ms, max 33.8 ms late; 19 wake-ups more
than 10 ms late, 1 more than 25 ms. A stall beyond 10 ms pushes a 20 ms
cycle past the PLC's watchdog (1.5 T = 30 ms) when the PLC's own work comes
on top, so the 600 s soak of `make availability` trips in the guest (on its
watchdog or peer deadline, as it must); a host with native vcan is the place
for that soak.
"""
import sys
import time

PERIOD_S = 0.020


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    n = int(seconds / PERIOD_S)
    t0 = time.monotonic()
    late_ms = []
    for k in range(1, n + 1):
        target = t0 + k * PERIOD_S
        d = target - time.monotonic()
        if d > 0:
            time.sleep(d)
        late_ms.append((time.monotonic() - target) * 1000.0)
    late_ms.sort()
    print("cycles %d: late p50 %.2f, p99 %.2f, p99.9 %.2f, max %.1f ms; > 10 ms: %d, > 25 ms: %d"
          % (n, late_ms[n // 2], late_ms[int(n * 0.99)], late_ms[int(n * 0.999)], late_ms[-1],
             sum(1 for x in late_ms if x > 10.0), sum(1 for x in late_ms if x > 25.0)))


if __name__ == "__main__":
    main()
