"""Franka Panda (its URDF, fitted bodies, SRDF pairs) from example-robot-data.

The tool tracks a circle while a ball moves in on the elbow; writes out/panda/replay.html
(open it in a browser, or `redundancy view out/panda`).

    python examples/panda.py [--seconds 6] [--out out/panda]
"""

from __future__ import annotations

from arm_demo import main

if __name__ == "__main__":
    main("panda")
