#!/usr/bin/env python3
"""The paper's findings (SPEC §7) checked on the laptop study with the scatter between windows.

Reads each case's analysis/blocks.csv (`spheroflow analyze CASE --block 0.5`) and
analysis/orientation_distribution.csv, and writes findings.md into OUT_DIR (default: beside this
file). For a claim "a > b" the block means are compared: it holds when a − b exceeds twice the
combined standard error sqrt(e_a² + e_b²), does not hold when b − a does, and is within the
scatter otherwise.
Usage: python3 results/laptop_study/findings.py STUDY_OUT [OUT_DIR]
"""
import csv
import math
import sys
from pathlib import Path

CASES = ["Drag", "L_Zast", "L_Sanj", "T_Zast", "T_Sanj", "All_Zast", "All_Sanj"]


def blocks(study, case):
    path = Path(study) / case / "analysis" / "blocks.csv"
    if not path.exists():
        return None
    with open(path) as f:
        return list(csv.DictReader(f))


def stat(rows, column):
    values = [float(r[column]) for r in rows]
    n = len(values)
    mean = sum(values) / n
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, math.sqrt(var / n), n


def window(data):
    """The blocks the cases were cut into, as `N blocks of S s, t = T0 to T1`, from the first case
    that has them (the cases of one study share them)."""
    rows = next((r for r in data.values() if r), None)
    if rows is None:
        return "no case analysed yet"
    first, last = float(rows[0]["block_start_s"]), float(rows[-1]["block_end_s"])
    length = float(rows[0]["block_end_s"]) - first
    return f"{len(rows)} blocks of {length:g} s, t = {first:g} to {last:g} s"


def verdict(difference, error):
    if difference > 2 * error:
        return "holds"
    if difference < -2 * error:
        return "does not hold"
    return "within scatter"


def peak(study, case):
    path = Path(study) / case / "analysis" / "orientation_distribution.csv"
    with open(path) as f:
        rows = list(csv.DictReader(f))
    best = max(rows, key=lambda r: float(r["f_p"]))
    return float(best["u_z_low"]), float(best["u_z_high"]), float(best["f_p"])


def main(study, out_dir):
    data = {c: blocks(study, c) for c in CASES}
    speed, spin = "mid_bed_mean_abs_vz_m_per_s", "mean_abs_angular_momentum_kg_m2_per_s"
    along, across = "fraction_abs_uz_above_0.9", "fraction_abs_uz_below_0.1"
    out = []

    def greater(claim, column, unit, a, b, scale=1.0):
        if data[a] is None or data[b] is None:
            out.append((claim, "not tested: needs " + ", ".join(c for c in (a, b) if data[c] is None), "not tested"))
            return
        (ma, ea, n), (mb, eb, _) = stat(data[a], column), stat(data[b], column)
        d, e = ma - mb, math.hypot(ea, eb)
        text = f"{a} {ma*scale:.4g} ± {ea*scale:.2g} vs {b} {mb*scale:.4g} ± {eb*scale:.2g} {unit}; difference {d*scale:+.3g} ± {e*scale:.2g} ({n} blocks)"
        out.append((claim, text, verdict(d, e)))

    def torque_leaves(claim, torque, lift):
        if any(data[c] is None for c in ("Drag", torque, lift)):
            out.append((claim, "not tested", "not tested"))
            return
        (md, ed, n), (mt, et, _), (ml, el, _) = (stat(data[c], speed) for c in ("Drag", torque, lift))
        d = abs(ml - md) - abs(mt - md)
        e = math.sqrt(ed**2 + et**2 + el**2)
        text = f"|{lift} − Drag| = {abs(ml-md):.3g}, |{torque} − Drag| = {abs(mt-md):.3g} m/s; margin {d:+.3g} ± {e:.2g} ({n} blocks)"
        out.append((claim, text, verdict(d, e)))

    def orientation(claim, case, along_wanted):
        if data[case] is None:
            out.append((claim, "not tested", "not tested"))
            return
        (ma, ea, n), (mc, ec, _) = stat(data[case], along), stat(data[case], across)
        lo, hi, f = peak(study, case)
        d = (ma - mc) if along_wanted else (mc - ma)
        text = f"{case}: share with |u_z| > 0.9 {ma:.3f} ± {ea:.3f}, with |u_z| < 0.1 {mc:.3f} ± {ec:.3f} ({n} blocks); largest f_p {f:.3g} in {lo:.2f} ≤ u_z < {hi:.2f}"
        out.append((claim, text, verdict(d, math.hypot(ea, ec))))

    greater("1. Zastawny lift raises v_z in the middle of the bed", speed, "m/s", "L_Zast", "Drag")
    greater("2. Sanjeevi lift raises v_z in the middle of the bed", speed, "m/s", "L_Sanj", "Drag")
    greater("3. Zastawny lift raises it more than Sanjeevi lift", speed, "m/s", "L_Zast", "L_Sanj")
    torque_leaves("4. Zastawny torque leaves v_z alone (changes it less than Zastawny lift)", "T_Zast", "L_Zast")
    torque_leaves("5. Sanjeevi torque leaves v_z alone (changes it less than Sanjeevi lift)", "T_Sanj", "L_Sanj")
    orientation("6. With drag only the rods lie along the flow", "Drag", True)
    orientation("7. Zastawny torque turns the rods across the flow", "T_Zast", False)
    orientation("8. Sanjeevi torque turns the rods across the flow", "T_Sanj", False)
    orientation("9. With Zastawny lift and torque the rods lie across the flow", "All_Zast", False)
    orientation("10. With Sanjeevi lift and torque the rods lie across the flow", "All_Sanj", False)
    # The shift the paper describes ("from along the flow to across it"), as differences from
    # Drag of the two shares, which hold even where f_p's largest bin stays at ±1.
    greater("7b. Zastawny torque lowers the share along the flow", along, "", "Drag", "T_Zast")
    greater("7c. Zastawny torque raises the share across the flow", across, "", "T_Zast", "Drag")
    greater("8b. Sanjeevi torque lowers the share along the flow", along, "", "Drag", "T_Sanj")
    greater("8c. Sanjeevi torque raises the share across the flow", across, "", "T_Sanj", "Drag")
    greater("11. Zastawny lift raises the angular momentum", spin, "× 1e-9 kg m²/s", "L_Zast", "Drag", 1e9)
    greater("12. Sanjeevi lift raises the angular momentum", spin, "× 1e-9 kg m²/s", "L_Sanj", "Drag", 1e9)
    greater("13. Zastawny torque damps the angular momentum", spin, "× 1e-9 kg m²/s", "Drag", "T_Zast", 1e9)
    greater("14. Sanjeevi torque damps the angular momentum", spin, "× 1e-9 kg m²/s", "Drag", "T_Sanj", 1e9)
    greater("15. Zastawny torque damps it with lift too", spin, "× 1e-9 kg m²/s", "L_Zast", "All_Zast", 1e9)
    greater("16. Sanjeevi torque damps it with lift too", spin, "× 1e-9 kg m²/s", "L_Sanj", "All_Sanj", 1e9)

    lines = [
        "# The paper's findings on the laptop study, with the scatter between windows",
        "",
        "Made by `python3 results/laptop_study/findings.py STUDY_OUT` from each case's `analysis/blocks.csv`",
        f"(`spheroflow analyze CASE --block 0.5`: {window(data)}). A claim a > b holds when",
        "the block means differ by more than twice their combined standard error, does not hold when they differ",
        "the other way by as much, and is within the scatter otherwise. Orientation claims compare the shares of",
        "rods with |u_z| > 0.9 and |u_z| < 0.1 (bands of equal width in |u_z|); 7b–8c (not in the study's own",
        "list) test the shift from along to across as the change of each share from Drag.",
        "",
        "| finding | numbers | verdict |",
        "|---|---|---|",
    ]
    cell = lambda s: s.replace("|", "\\|")
    lines += [f"| {cell(c)} | {cell(t)} | {v} |" for c, t, v in out]
    counts = {v: sum(1 for _, _, w in out if w == v) for v in ("holds", "does not hold", "within scatter", "not tested")}
    lines += ["", ", ".join(f"{k}: {n}" for k, n in counts.items())]
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    (Path(out_dir) / "findings.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(
        sys.argv[1] if len(sys.argv) > 1 else "out/laptop_study",
        sys.argv[2] if len(sys.argv) > 2 else Path(__file__).parent,
    )
