"""Tiago's arm (above its prismatic torso lift) from example-robot-data.

The tool tracks a circle while a ball moves in on the elbow; writes out/tiago_arm/replay.html
(open it in a browser, or `redundancy view out/tiago_arm`).

    python examples/tiago_arm.py [--seconds 6] [--out out/tiago_arm]
"""

from __future__ import annotations

from arm_demo import main

if __name__ == "__main__":
    main("tiago_arm")
