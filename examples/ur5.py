"""UR5 from example-robot-data.

The tool tracks a circle while a ball moves in on the elbow; writes out/ur5/replay.html
(open it in a browser, or `redundancy view out/ur5`).

    python examples/ur5.py [--seconds 6] [--out out/ur5]
"""

from __future__ import annotations

from arm_demo import main

if __name__ == "__main__":
    main("ur5")
