#!/usr/bin/env python3
"""Table 2 from two sweeps: default and tuned gains, by tyre law (standard library only).

    twmr sweep scenes/sweeps/table2_tyres.toml --out out
    twmr sweep scenes/sweeps/table2_tuned.toml --out out
    python3 scripts/table2/make_table.py out > docs/table2_laws.md

For each trajectory, ground and tyre law: the RMSE after the 20 s transient of each velocity
law (mm) with default and tuned gains, the best of the three marked, and the torque variation
(both wheels, N·m). A law is marked best only where it leads the next by more than 2 %;
otherwise the cell says "tie".
"""
import csv
import sys
from pathlib import Path

HEADER = """# Table 2 by tyre law, default and tuned gains

Written by `python3 scripts/table2/make_table.py OUT` from `twmr sweep scenes/sweeps/table2_tyres.toml --out OUT` and `twmr sweep scenes/sweeps/table2_tuned.toml --out OUT` (what it shows: [validation.md](validation.md#each-law-at-its-best-and-with-the-tyre-laws)). "best": the law whose RMSE after the 20 s transient leads the next by more than 2 %, else "tie". Full scene durations (circle, spiral 126 s; figure-eight 105 s), dt 1 ms, 4 substeps, our command limits.
"""
LAWS = ["paper", "smc", "fopid"]
MARGIN = 0.02


def load(directory, name):
    path = Path(directory) / f"{name}.sweep" / "table.csv"
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            key = (r["scene"], r["ground.mu"], r["tyre.model"], r["controller.velocity_law"])
            rows[key] = r
    return rows


def best(values):
    order = sorted(values, key=values.get)
    first, second = values[order[0]], values[order[1]]
    return order[0] if second > first * (1 + MARGIN) else "tie"


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out"
    sets = {"default": load(out, "table2_tyres"), "tuned": load(out, "table2_tuned")}
    cases = sorted({k[:3] for k in sets["default"]}, key=lambda k: (k[0], -float(k[1]), k[2]))
    print(HEADER)
    print("| scene | μ | tyre | gains | RMSE after 20 s, paper / smc / fopid (mm) | best | "
          "torque variation R+L, paper / smc / fopid (N·m) | slip time R+L, paper / smc / fopid (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for case in cases:
        for gains, rows in sets.items():
            r = {law: rows[case + (law,)] for law in LAWS}
            rmse = {law: float(r[law]["rmse_after_transient [m]"]) for law in LAWS}
            tv = {law: float(r[law]["torque_variation_right [N*m]"])
                  + float(r[law]["torque_variation_left [N*m]"]) for law in LAWS}
            slip = {law: float(r[law]["slip_time_right [s]"])
                    + float(r[law]["slip_time_left [s]"]) for law in LAWS}
            status = {r[law]["status"] for law in LAWS}
            note = "" if status == {"completed"} else " (" + ", ".join(sorted(status)) + ")"
            print(f"| {case[0]} | {case[1]} | {case[2]} | {gains}{note} | "
                  + " / ".join(f"{rmse[l] * 1e3:.3g}" for l in LAWS)
                  + f" | {best(rmse)} | "
                  + " / ".join(f"{tv[l]:.0f}" for l in LAWS) + " | "
                  + " / ".join(f"{slip[l]:.2f}" for l in LAWS) + " |")


if __name__ == "__main__":
    main()
