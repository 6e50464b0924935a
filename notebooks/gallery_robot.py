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
ROBOT = "irb6640"        # a shipped robot's short name or a robot description file
POSES = 200              # random joint values for the round trip

# %%
from drillrivet.reports import robot_gallery as G

robot = G.load(ROBOT)

# %% [markdown]
# # Robot gallery: {{ robot.name }}
#
# One page per robot, from the same notebook (`notebooks/gallery_robot.py`, run by
# `drillrivet gallery ROBOT`): the description, the closed-form family and its decomposition
# into subproblems, the symbolic proof of every branch, a round trip over random joint values
# and the arm. Lengths in mm, angles in degrees.
#
# ## The description
#
# From `{{ robot.source }}`. Every joint's axis and a point on it, at the zero pose in the base
# frame:

# %%
from drillrivet.reports.notebook import table

table(G.description_rows(robot))

# %% [markdown]
# ## The closed form

# %%
family, derivation = G.derivation_summary(robot)
singular = "; ".join(derivation.singular)

# %% [markdown]
# Family **{{ family }}**: {{ derivation.summary }}. The steps, in order (IK-Geo's subproblems;
# every root, least squares flagged):

# %%
table(G.step_rows(derivation))

# %% [markdown]
# Singular sets: {{ singular }}.
#
# ## The proof
#
# FK ∘ IK reduced to the identity, symbolically: each check with the number of branches it was
# proven on (of {{ len(derivation.branches) }}):

# %%
proof = G.proof_rows(derivation)
holding = sum(r["holds"] for r in proof)
table(proof)

# %% [markdown]
# {{ holding }} of {{ len(proof) }} checks hold.
#
# ## Round trip

# %%
trip = G.round_trip(robot, POSES)
recovered, poses, worst = trip["recovered"], trip["poses"], trip["worst residual (mm)"]

# %% [markdown]
# Over {{ poses }} random joint values inside the limits (away from the wrist singularity), the
# generating joints were among the closed form's answers for {{ recovered }}; the worst
# tool-point residual of an exact branch is {{ worst | .2e }} mm.
#
# ## The arm

# %%
fig = G.arm_figure(robot)
