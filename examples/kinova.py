"""Kinova Jaco (j2s6s200) from example-robot-data.

The tool tracks a circle while a ball moves in on the elbow; writes out/kinova/replay.html
(open it in a browser, or `redundancy view out/kinova`).

    python examples/kinova.py [--seconds 6] [--out out/kinova]
"""

from __future__ import annotations

from arm_demo import main

if __name__ == "__main__":
    main("kinova")
