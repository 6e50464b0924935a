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

# %% tags=["parameters"]
MACHINE = "xyzac"        # a shipped machine's short name (drillrivet.models.machine.shipped_machines)
GRID_A = 73              # tilts of the direction about x over [-90, 90] deg
GRID_B = 73              # tilts about y over [-90, 90] deg
WORK_MARGIN = 100.0      # mm: the maps' point lies this far above the lowest vertical reach

# %%
from drillrivet.models.machine import load_machine

# %% [markdown]
# # Machine gallery: {{ load_machine(MACHINE).name }}
#
# One page per shipped machine, all from the same notebook (`notebooks/gallery_machine.py`,
# run by `make report` once for each machine of `shipped_machines()` with `MACHINE` set in its
# `parameters` cell): the description, the closed form derived from it, the symbolic proof,
# a grid of targets solved, and the directions the machine can reach. Lengths in mm, angles in
# degrees.

# %%
import matplotlib.pyplot as plt
import numpy as np
import sympy as sp
from IPython.display import Math, display

from drillrivet.application.api import solve_batch
from drillrivet.reports.figures import plot_machine, plot_reason_map
from drillrivet.models.machine import load_machine
from drillrivet.reports.notebook import provenance_block, table
from drillrivet.reports.tables import reason_labels, reason_map, tilted_directions, working_point
from drillrivet.symbolic.derive import derive
from drillrivet.symbolic.proof import prove

machine = load_machine(MACHINE)
provenance_block(machine=machine)

# %% [markdown]
# ## {{ machine.name }}: the description
#
# From `{{ machine.source }}`. The tool chain is {{ ' → '.join(machine.tool_chain) }}, the work
# chain {{ ' → '.join(machine.work_chain) or '(none)' }}. Every joint, at the zero pose in the
# base frame:

# %%
table([{"joint": n, "type": j.type, "axis (unit vector)": str(tuple(float(v) for v in j.axis)),
        "point on the axis (mm)": "" if j.point is None else str(tuple(round(float(v), 3) for v in j.point)),
        "limits (mm or deg)": "[{:g}, {:g}]".format(*(np.degrees(j.limits) if j.revolute else j.limits)),
        "limit assumed": j.assumed} for n, j in machine.joints.items()])

# %%
P_zero = machine.tool_point - machine.work_origin        # the tool point in the work frame, zero pose
P_work = working_point(machine, margin_mm=WORK_MARGIN)  # near the work: where the maps are taken
fig = plot_machine(machine)
plt.show()

# %% [markdown]
# ## The closed form, derived
#
# `drillrivet.symbolic.derive` decides the decomposition from the description:
# the steps below, then its assignments.

# %%
d = derive(machine)
table([{"step": i, "decomposition": text} for i, text in enumerate(d.decomposition, 1)])

# %%
for var, expr in d.assignments:
    display(Math(sp.latex(var) + " = " + sp.latex(expr)))

# %% [markdown]
# ## The proof
#
# FK(IK(P, O)) − (P, O) simplifies to 0 for both forms, both roots and both half-spaces
# (and the dependents, where the machine has them):

# %%
checks = prove(machine)
proved = all(c.ok for c in checks)
table([{"check": c.name, "form": c.form, "branch s": c.branch, "half-space": c.half_space,
        "residual": "0" if c.ok else str(list(c.residual))} for c in checks])

# %% [markdown]
# ## A grid of targets solved, and the directions the machine reaches
#
# Near the work: at P = ({{ ', '.join(f'{v:g}' for v in P_work) }}) mm in the work frame, the
# tool point of the zero pose (at z = {{ P_zero[2] | g }} mm) lowered to {{ WORK_MARGIN | g }} mm above the
# lowest height at which the tool still reaches the work along z (the zero pose itself is far
# above the work, where every direction is reachable). The direction O is tilted from the work
# frame's z axis by a about x and b about y,
# each over [−90°, 90°]. The maps show where each branch keeps every axis inside its limits,
# elsewhere the first axis outside them; `solve_batch` then solves every reachable direction
# (branch selection as in `drillrivet ik`).

# %%
a = np.linspace(-90, 90, GRID_A)
b = np.linspace(-90, 90, GRID_B)
fig = plot_reason_map(machine, P_work, a, b, titles=["branch s = +1", "branch s = −1"])
plt.show()
codes = {s: reason_map(machine, P_work, a, b, s) for s in (1, -1)}
reach = (codes[1] == 0) | (codes[-1] == 0)
O = tilted_directions(a, b)[reach.ravel()]
batch = solve_batch(np.tile(P_work, (len(O), 1)), O, machine) if len(O) else None
n_solved = 0 if batch is None else len(batch.branch)
n_principal = 0 if batch is None else int(np.sum(batch.branch == 1))
labels = reason_labels(machine)
first = {labels[c]: int(np.sum((codes[1] == c) & ~reach)) for c in np.unique(codes[1][~reach])} if (~reach).any() else {}

# %% [markdown]
# {{ 100 * reach.mean() | .1f }} % of the {{ reach.size }} directions are reachable;
# `solve_batch` solved all {{ n_solved }} of them ({{ n_principal }} on the principal branch).
# Where neither branch is feasible, the principal branch's first limit is: {{ ', '.join(f'{k} ({v})' for k, v in first.items()) or 'none' }}.
#
# ## Glossary
#
# | symbol | meaning |
# |---|---|
# | P, O | target point (mm) and unit direction in the work frame |
# | a, b | tilts of O from the work frame's z axis about x and about y (deg) |
# | s | branch of the direction equation (subproblem 2): +1 principal, −1 the other root |
# | h, cX, sX | the algebraic form's $\sqrt{\cdot}$ term and the cosine and sine of angle X |
# | tool chain, work chain | the joints from the base to the tool and to the work (table, bracket) |
# | FK, IK | forward and inverse kinematics |

# %% [markdown] tags=["summary"]
# ## Summary
#
# | check | verdict | key numbers |
# |---|---|---|
# | description | {{ machine.name }} | {{ len(machine.joints) }} joints; tool chain {{ '-'.join(machine.tool_chain) }}, work chain {{ '-'.join(machine.work_chain) or 'none' }} |
# | derivation | {{ len(d.decomposition) }} steps | {{ len(d.assignments) }} assignments |
# | symbolic proof | {{ 'proved' if proved else 'FAILED' }} | {{ len(checks) }} residuals |
# | reachable directions (±90° × ±90°) | {{ 100 * reach.mean() | .1f }} % | {{ n_solved }} solved by solve_batch, at z = {{ P_work[2] | g }} mm ({{ WORK_MARGIN | g }} mm above the lowest vertical reach) |
