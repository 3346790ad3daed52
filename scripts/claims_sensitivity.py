"""How the book's claims on the REDIESTRO stand-in move with the values the book does not give.

    PYTHONPATH=src python scripts/claims_sensitivity.py

Runs variants of the shipped scenarios (gains K_pP, K_pO; the variable-damping constant c and
length L; the moving object's speed) and prints the numbers quoted in docs/rediestro.md
("Where the claims fail, and why"). Each variant is the shipped file with one TOML value
replaced; nothing is written.
"""

from __future__ import annotations

import tomllib

import numpy as np

from redundancy.reproduce import scenario_dir
from redundancy.scenario import build_scenario


def run(name: str, edit=None) -> dict:
    raw = tomllib.loads((scenario_dir() / f"{name}.toml").read_text())
    if edit:
        edit(raw)
    return build_scenario(raw, base_dir=scenario_dir()).run().columns


def gains(kp: float, ko: float):
    def edit(raw):
        raw["tasks"]["position"]["gain"] = kp
        raw["tasks"]["orientation"]["gain"] = ko

    return edit


def main() -> None:
    print("Fig. 3.12(d): max |e_O component| (rad) against K_pO (book: 5e-4)")
    for ko in (10.0, 30.0, 100.0, 150.0):
        c = run("fig3_12cd", gains(10.0, ko))
        print(f"  K_pO {ko:5.0f} 1/s: {max(np.abs(c[k]).max() for k in ('eox', 'eoy', 'eoz')):.2e}")

    print("Fig. 3.12(a): max |e_P component| (m) against K_pP (book: 6e-3)")
    for kp in (10.0, 30.0, 100.0):
        c = run("fig3_12ab", gains(kp, 10.0))
        print(f"  K_pP {kp:5.0f} 1/s: {max(np.abs(c[k]).max() for k in ('epx', 'epy', 'epz')):.2e}")

    print("Fig. 3.13: max errors, W_v = I vs 20 I, against the gains (K_pP, K_pO)")
    for kp, ko in ((10.0, 10.0), (10.0, 30.0), (10.0, 100.0), (30.0, 30.0), (100.0, 100.0)):
        a, d = run("fig3_13abc", gains(kp, ko)), run("fig3_13def", gains(kp, ko))
        print(f"  K = ({kp:3.0f}, {ko:3.0f}): max e_P {a['ep_norm'].max() * 1e3:6.2f} vs "
              f"{d['ep_norm'].max() * 1e3:5.2f} mm, max e_O {a['eo_norm'].max():.3f} vs "
              f"{d['eo_norm'].max():.3f} rad")

    print("Fig. 3.14: comparisons won (of 8) by the variable W_v against fixed I and 20 I")
    base = [run("fig3_13abc"), run("fig3_13def")]

    def meas(c):
        return np.array([c["ep_norm"].max(), c["eo_norm"].max(), c["ep_norm"][-1],
                         c["eo_norm"][-1]])

    for length in (100.0, 250.0, 500.0, 1000.0):
        for gain in (0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0):
            def edit(raw, gain=gain, length=length):
                raw["damping"]["gain"] = gain
                raw["damping"]["length"] = length

            c = run("fig3_14_variable", edit)
            wins = sum(int((meas(c) <= meas(b)).sum()) for b in base)
            print(f"  L {length / 1e3:4.2f} m, c {gain:4.2f}: {wins}/8, W_v "
                  f"{c['wv'].min():.2f}..{c['wv'].max():.2f}, max e_P "
                  f"{c['ep_norm'].max() * 1e3:.1f} mm")

    print("Fig. 3.17: the object's speed (start 2.5 s of travel before y = 500 mm);"
          " rad/s")
    for v in (200.0, 150.0, 100.0):
        out = []
        for name in ("fig3_17_w1e-2", "fig3_17_w1e-4", "fig3_17_w1e-5", "moca_smooth"):
            def edit(raw, v=v):
                ob = raw["obstacles"][0]
                ob["center"][1] = 500.0 + 2.5 * v
                ob["motion"]["velocity"][1] = -v

            c = run(name, edit)
            k = int(np.argmax(c["n_active"] > 0))  # the step the object enters the SOI
            jump = abs(c["qd_norm"][k] - c["qd_norm"][k - 1])
            out.append(f"{name.split('_')[-1]}: min d {np.nanmin(c['dmin_obstacle']) * 1e3:5.1f}"
                       f" mm, max |q_dot| {c['qd_norm'].max():.2f}, entry jump {jump:.2f}")
        print(f"  {v:3.0f} mm/s  " + ";\n            ".join(out))


if __name__ == "__main__":
    main()
