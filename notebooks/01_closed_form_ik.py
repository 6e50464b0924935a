# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Closed-form IK of the gantry drilling-riveting machine (seed 000)
#
# Zhou, Zhai, Pan and Yang (2017) solve the inverse kinematics ("posture adjustment") of a
# 5-coordinate gantry drilling-riveting machine by screw theory and check it once in CATIA.
# This report derives their closed form again with sympy from the machine description, proves
# it, reproduces their Tables 1 and 2, lists the misprints the derivation exposed, and checks
# the closed form against Drake's numerical inverse kinematics. Lengths are in mm and angles
# in degrees; the symbols are defined in the glossary at the end.

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Math, display

from drillrivet.reports.figures import crosscheck_zero_counts, plot_crosscheck, plot_machine, plot_reason_map
from drillrivet.models.machine import load_example, load_machine
from drillrivet.reports.notebook import glossary, provenance_block, table
from drillrivet.reports.tables import reason_labels, reason_map, table1_rows
from drillrivet.symbolic.chains import SymbolicMachine
from drillrivet.symbolic.derive import derive
from drillrivet.symbolic.proof import prove
from drillrivet.application.workspace import wide_limits

machine, example = load_machine(), load_example()

# %% tags=["parameters"]
CROSSCHECK_SAMPLES = 200     # random reachable targets per cross-check case
MAP_TILT_A = 121             # grid points of the normal's tilt about x (feasibility map)
MAP_TILT_B = 81              # grid points of the tilt about y

# %%
provenance_block(machine=machine)

# %% [markdown]
# ## 1. The machine
#
# The description (`models/data/seed000_gantry.yaml`) is the one source of the geometry: the
# figure is drawn from it at the zero pose. The gantry axis X carries two effectors. The lower
# one (Y2, then A2 about x through $P_{A2}$) holds the bucking bar $O_t$. The upper one (Y1, Z5,
# then A1 about x through $P_{A1}$) holds the drilling tool, whose tip T is $l_{T1}$ below
# $P_{A1}$. The bracket (frame $O_w$) carrying the panel stands on four POGO columns Z1–Z4;
# together they realise the bracket's height Z and its tilt B about y.

# %%
fig = plot_machine(machine, target=(example.point, example.normal))
plt.show()

# %% [markdown]
# ## 2. Product-of-exponentials model
#
# Three open chains from the base frame $O_b$ (Eq. 2–4): the lower effector X → Y2 → A2, the
# bracket Z → B and the upper effector X → Y1 → Z5 → A1. Each joint is $e^{\hat\xi\theta}$ of
# Eq. (1), built from the description with the geometry kept symbolic:

# %%
sm = SymbolicMachine(machine)
for chain in ("lower", "bracket", "upper"):
    display(Math(rf"g_{{\mathrm{{{chain}}}}} = " + sp.latex(sp.simplify(sm.chain(chain)))))

# %% [markdown]
# The rivet point P and normal O in the bracket frame are the lower tool point and axis seen
# from the bracket (Eq. 6): $g_{wr} = g_{bw}^{-1}\, g_{lower}$.
#
# ## 3. The derivation
#
# The rotation comes first: Paden–Kahan subproblem 2 on $e^{\hat\omega_{A2}A_2}u =
# e^{\hat\omega_B B}O$ has two roots, s = ±1. Then the prismatic joints follow by a linear
# solve, the POGO heights from Z and B, the upper axis by subproblem 1, and the upper tip by a
# linear solve. Its unsolvable component is a condition on the geometry.

# %%
d = derive(machine)
for var, expr in d.assignments:
    display(Math(sp.latex(var) + " = " + sp.latex(expr)))

# %% [markdown]
# The compatibility condition on the geometry (coaxial A axes, Eq. 15):

# %%
for e in d.compatibility:
    display(Math(sp.latex(e) + " = 0"))

# %% [markdown]
# The generated runtime module (`drillrivet/generated/seed000_gantry.py`) uses the algebraic form. The
# cosine and sine of every derived angle atan2(y, x) are x/r and y/r, so the only
# transcendental calls are the two atan2 of the reported angles:

# %%
for var, expr in d.algebraic[:7]:
    display(Math(sp.latex(var) + " = " + sp.latex(expr)))

# %% [markdown]
# **Proof.** For both forms, both roots and both half-spaces of the unit normal, the derived
# values substituted into the chains give FK(IK(P, O)) − (P, O) = 0, the upper tool tip on
# the bucking bar, and opposite tool axes. Each entry is the residual that sympy simplifies
# (0: identically zero).

# %%
checks = prove(machine)
cases = [(s, h) for s in (1, -1) for h in (1, -1)]
proof_rows = []
for form in ("trigonometric", "algebraic"):
    for name in dict.fromkeys(c.name for c in checks):
        row = {"form": form, "residual": name}
        for s, h in cases:
            c = next(c for c in checks if (c.form, c.name, c.branch, c.half_space) == (form, name, s, h))
            row[f"s={s:+d}, dz{'>' if h > 0 else '<'}0"] = "0" if c.ok else str(list(c.residual))
        proof_rows.append(row)
proved = all(c.ok for c in checks)
table(proof_rows)

# %% [markdown]
# ## 4. Table 1 reproduced
#
# The paper's example (P and O in the bracket frame, Sect. 3) through the closed form, beside
# the printed Table 1. `drillrivet ik` prints the same rows.

# %%
rows = table1_rows(machine, example)
t1_matched = sum(bool(r["match"]) for r in rows)
t1_printed = sum(r["table1"] is not None for r in rows)
table([{"axis": r["axis"], "unit": r["unit"], "drillrivet (mm or deg)": r["value"],
        "rounded (mm or deg)": r["rounded"], "Table 1 (mm or deg)": r["table1"],
        "difference (mm or deg)": r["diff"], "equal at every printed digit": r["match"]} for r in rows],
      floatfmt=".6f")

# %% [markdown]
# ## 5. Table 2 reproduced with Drake's forward kinematics
#
# A Drake `MultibodyPlant` generated from the same description gives the world coordinates of
# the upper tool tip, the rivet point and the lower bucking-bar point (`drillrivet fk
# --table2`). It uses the POGO closed chain for the printed Table 1 values and the serial
# bracket for the closed form's.

# %%
from drillrivet.application.crosscheck import table2_report

t2 = table2_report(machine, example)
names = {"table1": "Drake FK of Table 1", "closed_form": "Drake FK of the closed form"}
table([{"source": names[src], "point": k.replace("_", " "), "x (mm)": v[0], "y (mm)": v[1], "z (mm)": v[2],
        "paper x (mm)": t2.paper[k][0], "paper y (mm)": t2.paper[k][1], "paper z (mm)": t2.paper[k][2],
        "dx (mm)": t2.diffs(src)[k][0], "dy (mm)": t2.diffs(src)[k][1], "dz (mm)": t2.diffs(src)[k][2]}
       for src, pts in t2.drake.items() for k, v in pts.items()], floatfmt=".4f")

# %%
b = t2.bounds["table1"]
r = t2.required
po = t2.offsets(t2.paper)
gap_bound = b.bound["tool_tip-bucking_bar"][0]
max_dyz = max(abs(t2.diffs("table1")[k][i]) for k in t2.paper for i in (1, 2))

# %% [markdown]
# In y and z Drake reproduces Table 2 to {{ 1000 * max_dyz | .0f }} µm at most. In x the three
# points coincide in every model of the printed geometry, while the paper puts its tool tip
# and bucking bar on either side of its rivet point. The gap between tool tip and bucking bar
# does not depend on any axis value (X is shared, A1 and A2 turn about x). Half a unit in the
# last printed digit of every input moves it by at most ±{{ gap_bound | .4f }} mm, against the
# paper's {{ po['tool_tip-bucking_bar'][0] | .3f }} mm (its tool tip is
# {{ po['tool_tip-rivet_point'][0] | +.3f }} mm and its bucking bar
# {{ po['bucking_bar-rivet_point'][0] | +.3f }} mm from its rivet point in x).
#
# Table 2's x is reproduced if the CATIA model put the upper axis at x = {{ r['x_A1'] | .3f }} mm
# and the lower at x = {{ r['x_t'] | .3f }} mm (described: {{ r['x_t_described'] | .2f }} for
# both), or tilted the tool axes by {{ r['tilt_upper_mrad'] | .3f }} / {{ r['tilt_lower_mrad'] | .3f }}
# mrad in the x-z plane. The paper does not say which (`docs/table2.md`).
#
# ## 6. Errata of the printed formulas
#
# `drillrivet check docs/printed/seed000.yaml`: every formula printed in Sect. 2-3, transcribed
# as data, with the checker's verdict against the derivation (`docs/errata_seed000.md`).

# %%
from drillrivet.symbolic.errata import table as errata_table

from drillrivet.symbolic.errata import errata as errata_list
from drillrivet.symbolic.errata import seed000_check

check_result = seed000_check()
errata_rows = errata_table(check_result)
n_errata = len(errata_list(check_result))
table(errata_rows, columns=["id", "checks", "verdict", "max |diff|",
                            "example (printed / derived)", "diagnosis"])

# %% [markdown]
# ## 7. Cross-check against Drake's inverse kinematics
#
# Seeded random reachable targets in the workspace are solved by the closed form and by a Drake
# `InverseKinematics` program (SNOPT) in four cases: serial bracket; closed-chain POGO bracket;
# wide limits, so that both branches are feasible; and from the zero pose with no closed-form
# input (`drillrivet crosscheck`).

# %%
from drillrivet.application.crosscheck import crosscheck

cc = crosscheck(samples=CROSSCHECK_SAMPLES, seed=0, machine=machine)
summary = cc.as_dict()
n_solves = sum(c["solves"] for c in summary["cases"].values())
max_diff = max(summary["max_abs_diff"].values())
zeros = crosscheck_zero_counts(cc)
table([{"case": k, "solves (count)": c["solves"], "Drake failures (count)": c["failures"],
        "branches found +1/-1 (count)": f"{c['branches_found']['+1']}/{c['branches_found']['-1']}",
        "exactly equal values (count)": f"{zeros[k][0]} of {zeros[k][1]}",
        "median time per Drake solve (ms)": 1e3 * c["median_time_s"]}
       for k, c in summary["cases"].items()], floatfmt=".3f")

# %%
fig = plot_crosscheck(cc)
plt.show()

# %% [markdown]
# {{ summary['failures'] }} Drake failures in {{ n_solves }} solves. The largest difference over
# every axis is {{ max_diff | .1e }} (mm or deg), against the acceptance of 1e-6 (dashed). The
# differences are those of SNOPT's stopping tolerance, not of the closed form: its own
# round-off is near the spacing of doubles, 1e-13 mm at 1000 mm.
#
# **The spike at the left.** A log axis cannot show 0. Where Drake's value and the closed
# form's are the same double (the difference is exactly 0), the difference is counted at
# 1e-16, left of the dotted line at the machine epsilon (2.2e-16). That happens for
# {{ sum(z for z, _ in zeros.values()) }} of {{ sum(n for _, n in zeros.values()) }}
# differences, mostly X, A2 and B, and in every case including the zero-start one (see the
# table above), so it is not an artefact of starting SNOPT at the closed form's solution. The
# smallest nonzero differences are one spacing of doubles at the axis value,
# {{ np.spacing(1000.0) | .1e }} mm at 1000 mm and {{ np.spacing(20.0) | .1e }}° at 20°.
# Timings are in [BENCHMARKS.md](../BENCHMARKS.md) (`python -m benchmarks`), measured side by side;
# the medians above come from this run on a shared machine.
#
# ## 8. Where each branch is feasible
#
# A panel presents the rivet normal O within some tens of degrees of the bracket's z axis:
# mostly about x (the fuselage's curvature, tilt a), little about y (tilt b). Over such
# directions, at the example's rivet point, the maps show where each root of A2 keeps every
# axis inside the (assumed) limits, POGO columns Y1 and Z5 included. Elsewhere the colour names
# the first axis outside its limits, in the order X, Y1, Y2, Z, Z1–Z4, Z5, A1, A2, B.

# %%
a = np.linspace(-60, 60, MAP_TILT_A)
b = np.linspace(-10, 10, MAP_TILT_B)
fig = plot_reason_map(machine, example.point, a, b,
                      titles=[f"s = +1 (principal), description's limits", "s = −1, description's limits"])
plt.show()
wide = wide_limits(machine)
fig = plot_reason_map(wide, example.point, a, b,
                      titles=[f"s = +1, wide rotary limits (±200°)", "s = −1, wide rotary limits (±200°)"])
plt.show()

# %%
labels = reason_labels(machine)
maps = {(lim, s): reason_map(m, example.point, a, b, s) for lim, m in (("description", machine), ("wide", wide))
        for s in (1, -1)}
feasible_pct = {k: 100 * np.mean(v == 0) for k, v in maps.items()}
table([{"limits": lim, "branch": f"{s:+d}", "feasible (% of grid)": feasible_pct[lim, s],
        **{f"first reason {labels[c]} (% of grid)": 100 * np.mean(maps[lim, s] == c) for c in range(1, len(labels))
           if any(np.any(v == c) for v in maps.values())}}
       for lim, s in maps], floatfmt=".1f")

# %% [markdown]
# With the description's limits only the principal branch is ever feasible: the second root
# turns A2 by 180° − A2, which puts X and the rotary axes far outside their limits. The
# principal branch ends where A1 and A2 reach ±35° (tilt a) and where B reaches ±5° (tilt b).
# Once the rotary limits are widened the second root becomes feasible, and the
# linear axes decide.
#
# ## 9. The adjustment in 3-D
#
# [adjustment.html](adjustment.html), written by `make report` beside this report, animates the
# Drake plant from the zero pose to the adjusted pose of the example, with the rivet point and
# its normal. It is a self-contained Meshcat page that needs no server.

# %% [markdown]
# ## Glossary
#
# | symbol | meaning |
# |---|---|
# | $O_b$ | base frame of the machine (CATIA world frame); every point of the description is given in it at the zero pose |
# | $O_w$ | bracket (workpiece table) frame; it moves with Z and B; P and O are given in it |
# | $O_t$ | lower effector's bucking-bar point, origin of the lower tool frame |
# | T | upper (drilling) tool tip, $P_{A1} + l_{T1}$ times the upper tool axis |
# | $P_{A1}$, $P_{A2}$ | points on the rotation axes of A1 (upper effector) and A2 (lower effector) |
# | $P_{A1\,x}$, $O_{w\,z}$, … | coordinates (mm) of those points in $O_b$ at the zero pose |
# | $l_{T1}$ | upper tool length, tool tip to the A1 centre ({{ machine.lengths['l_T1'] | g }} mm) |
# | $l_{T2}$ | lower tool length, bucking bar to the A2 centre ({{ machine.lengths['l_T2'] | g }} mm) |
# | $l_{12}$, $l_{23}$ | POGO column spacings along x and y ({{ machine.lengths['l12'] | g }} and {{ machine.lengths['l23'] | g }} mm) |
# | $Z_{1\,at\,x}$, $Z_{1\,at\,z}$, … | x and z (mm) of POGO column Z1's ball point in the bracket frame, relative to $O_w$ (same for Z2–Z4) |
# | P = (px, py, pz) | rivet point in the bracket frame (mm) |
# | O = (dx, dy, dz) | unit surface normal at P in the bracket frame |
# | X, Y1, Y2, Z5 | prismatic axes (mm): gantry, upper and lower effector y, upper effector z |
# | Z, B | bracket height (mm) and tilt about y (deg), realised by the POGO columns Z1–Z4 (mm) |
# | A1, A2 | rotations about x of the upper and lower effectors (deg) |
# | s | branch: +1 principal root of A2, −1 the other root (π − A2, with B + π) |
# | h | $\sqrt{dx^2 + dz^2}$, the normal's component perpendicular to the B axis |
# | cA2, sA2, cB, sB, cA1, sA1 | cosine and sine of A2, B, A1 in the algebraic form |
# | $\xi$, $\hat\xi$, θ | a joint's twist, its 4 × 4 matrix form and the joint value, in $e^{\hat\xi\theta}$ |
# | $g_{lower}$, $g_{upper}$, $g_{bracket}$ | product-of-exponentials pose of each chain's end frame in $O_b$ |
# | $g_{bw}$, $g_{wr}$ | pose of the bracket in the base frame; pose of the rivet frame in the bracket frame |
# | $\omega_{A2}$, $\omega_B$, u | unit axes of A2 and B; the lower tool axis at the zero pose |
# | SNOPT | the sparse nonlinear optimiser Drake's inverse kinematics uses |

# %% [markdown] tags=["summary"]
# ## Summary
#
# **Checked:** the closed-form posture IK of seed 000, derived with sympy from the machine
# description and generated as numpy code, against the paper's Table 1 and Table 2, against a
# symbolic proof, and against Drake's numerical inverse kinematics.
#
# | check | verdict | key numbers |
# |---|---|---|
# | symbolic proof, FK(IK(P, O)) = (P, O), both roots and forms | {{ 'proved' if proved else 'FAILED' }} | {{ len(checks) }} residuals, all identically 0 |
# | Table 1 (CATIA example) | {{ t1_matched }} of {{ t1_printed }} equal | every printed digit (X = {{ rows[0]['value'] | .3f }} mm, A2 = {{ rows[-2]['value'] | .4f }}°) |
# | Table 2 with Drake FK | y, z reproduced; x not | y, z within {{ 1000 * max_dyz | .0f }} µm; paper's x gap {{ po['tool_tip-bucking_bar'][0] | .3f }} mm against ±{{ gap_bound | .4f }} mm from rounding |
# | Drake IK cross-check | {{ 'pass' if summary['ok'] else 'FAIL' }} | {{ summary['failures'] }} failures in {{ n_solves }} solves; largest difference {{ max_diff | .1e }} mm or deg (accepted: 1e-6) |
# | branch feasibility, tilts ±60° × ±10° | principal branch only | s = +1 feasible on {{ feasible_pct['description', 1] | .0f }} % of the grid, s = −1 on {{ feasible_pct['description', -1] | .0f }} % (description's limits) |
# | errata of the printed formulas | {{ n_errata }} misprinted formulas | of {{ len(errata_rows) }} checked; each with its diagnosis in § 6 |
