"""UFactory xArm7 from example-robot-data.

The tool tracks a circle while a ball moves in on the elbow; writes out/xarm7/replay.html
(open it in a browser, or `redundancy view out/xarm7`).

    python examples/xarm7.py [--seconds 6] [--out out/xarm7]
"""

from __future__ import annotations

from arm_demo import main

if __name__ == "__main__":
    main("xarm7")
