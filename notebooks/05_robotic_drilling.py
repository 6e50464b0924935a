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
# # Robotic drilling
#
# A hole is a point and a drill axis: five constraints. A six-axis arm keeps one free degree,
# the **roll** ψ about the drill axis. This report takes an ABB IRB 6640 carrying an offset
# drilling end effector and asks five questions. How does the choice of roll change the hole's
# deflection under the drilling thrust? How much does the roll chosen by drillrivet gain over
# a fixed roll on a panel of holes, and how much joint motion does choosing the panel as one
# sequence save? How far off is the nominal closed form on a robot whose kinematics deviate
# from the nominal, and does the calibrated solver recover the joints? And does seed 001's
# posture adjustment, with the rangefinder rig on the robot's tool, put the drill on the
# measured normal within its reported uncertainty?
#
# **Model.** `solve_drilling(point, axis, machine=robot, criterion=...)` sweeps the roll over
# [0°, 360°) on every branch of the robot's generated closed form, keeps the candidates inside
# the joint limits and away from the wrist singularity (|sin q5| ≥ 0.05), and refines the best
# by Brent's method. The criterion here is the lateral hole deflection |(J K⁻¹ Jᵀ w)⊥| under a
# thrust w of 200 N along the drill axis, with an *assumed* diagonal joint stiffness K. The
# posture adjustment `adjust(rig, L, None, current, machine=robot)` measures the normal at the
# current joints, carries it into the base frame by the forward kinematics, takes the hole
# where the current tool axis meets the surface, and solves the drilling task with the roll
# nearest the current joints.
#
# **Method.** The robot is IK-Geo's IRB 6640 with ABB's limits; the end effector puts the tool
# point 250 mm out along the flange and 150 mm off it. The holes lie on a vertical cylindrical
# skin (radius 2.5 m) in front of the robot. Readings come from ray–plane intersection with a
# true rig drawn from its calibration covariance plus Gaussian noise. Lengths are in mm, angles
# in degrees, stiffness in N·m/rad; the symbols are defined in the glossary at the end.

# %%
import matplotlib.pyplot as plt
import numpy as np
from scipy.stats import chi2

from drillrivet.reports import robot_study as S
from drillrivet.reports.notebook import table

robot = S.drilling_robot()
rig = S.example_rig("tool")

# %% tags=["parameters"]
PANEL_HOLES = 200            # holes of the panel (section 2)
POSES = 500                  # random poses per perturbed robot (section 3)
ADJUST_TRIALS = 1000         # Monte Carlo trials of the adjust loop (section 4)
SIGMAS = [(0.1, 0.1), (0.5, 0.5)]   # (offset std mm, axis tilt std mrad) of the perturbed robots

# %%
S.provenance_block(robot, rig)

# %% [markdown]
# ## 1. The roll sweep of one hole
#
# The first hole of the panel, every roll in 1° steps and every branch. A curve is missing
# where the branch leaves the joint limits or comes within 2.9° of the wrist singularity.
# The dot marks drillrivet's choice. The two wrist branches of one arm configuration (solid
# and dashed, same colour) are the same physical arm: their deflections coincide, their margins
# differ through the limits of joints 4 and 6.

# %%
points, normals = S.panel(PANEL_HOLES, seed=0)
sweep = S.roll_sweep(robot, points[0], normals[0], criterion="deflection")
margin = S.roll_sweep(robot, points[0], normals[0], criterion="margin")
fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharex=True)
for b, lab in enumerate(sweep.labels):
    if np.isfinite(sweep.values[:, b]).any():
        style = {"lw": 2.4 if b % 2 == 0 else 1.2, "ls": "-" if b % 2 == 0 else "--",
                 "color": f"C{b // 2}", "label": f"{b + 1}: {lab}"}
        axes[0].plot(sweep.roll_deg, sweep.values[:, b], **style)
        axes[1].plot(margin.roll_deg, margin.values[:, b], **style)
c = sweep.choice
axes[0].plot([c.roll_deg], [c.value], "ko", ms=7, label="chosen")
axes[1].plot([margin.choice.roll_deg], [margin.choice.value], "ko", ms=7)
axes[0].set_ylabel("lateral deflection (mm)")
axes[1].set_ylabel("smallest joint-limit margin (deg)")
for ax, t in zip(axes, ("criterion deflection (minimised)", "criterion margin (maximised)")):
    ax.set_xlabel("roll ψ (deg)")
    ax.set_title(t)
    ax.grid(alpha=0.3)
fig.legend(*axes[0].get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=8, frameon=False)
fig.tight_layout(rect=(0, 0.16, 1, 1))

# %%
n_branches = int(np.isfinite(sweep.values).any(axis=0).sum())
admissible = int(np.isfinite(sweep.values).sum())
lo_b, hi_b = float(np.nanmin(sweep.values)), float(np.nanmax(sweep.values))

# %% [markdown]
# {{ n_branches }} of 8 branches reach this hole, with {{ admissible }} admissible
# (roll, branch) samples. The deflection ranges from {{ lo_b | .4f }} mm to {{ hi_b | .4f }} mm
# over them. The choice is roll {{ c.roll_deg | .2f }}°, branch {{ c.branch }} ({{ c.label }}),
# {{ c.value | .4f }} mm. The margin criterion picks roll {{ margin.choice.roll_deg | .2f }}°
# with {{ margin.choice.value | .1f }}° to the nearest limit.

# %% [markdown]
# ## 2. The chosen roll against a fixed roll over a panel
#
# For each of the panel's holes: the deflection at the roll drillrivet chooses, the best branch
# at a fixed roll of 0° (the tool's roll reference in the tangent basis), and the worst admissible
# (roll, branch) sample, against a ±0.2 mm hole-position tolerance.

# %%
pd = S.panel_deflection(robot, points, normals, fixed_roll_deg=0.0)
both = np.isfinite(pd.chosen) & np.isfinite(pd.fixed)
ratio = pd.fixed[both] / pd.chosen[both]
rows = [{"pick": name, **{k: v for k, v in S.summary_stats(x).items()}}
        for name, x in (("chosen roll", pd.chosen), ("fixed roll 0°, best branch", pd.fixed),
                        ("worst admissible", pd.worst))]
table([{"pick": r["pick"], "holes": r["n"], "median (mm)": r["median"], "p90 (mm)": r["p90"],
        "max (mm)": r["max"]} for r in rows], floatfmt=".4f")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4.0))
bins = np.linspace(0, np.nanmax(pd.worst) * 1.05, 30)
for x, lab in ((pd.chosen, "chosen roll"), (pd.fixed, "fixed roll 0°, best branch"), (pd.worst, "worst admissible")):
    axes[0].hist(x[np.isfinite(x)], bins=bins, histtype="step", lw=1.5, label=lab)
axes[0].set_xlabel("lateral deflection under 200 N (mm)")
axes[0].set_ylabel("holes")
axes[0].legend(fontsize=8)
axes[1].hist(ratio, bins=30, color="C1")
for ax in axes:
    ax.yaxis.set_major_locator(plt.MaxNLocator(integer=True))
axes[1].set_xlabel("fixed-roll deflection / chosen-roll deflection")
axes[1].set_ylabel("holes")
for ax in axes:
    ax.grid(alpha=0.3)
fig.tight_layout()

# %%
reach = int(np.isfinite(pd.chosen).sum())
fixed_missing = int((np.isfinite(pd.chosen) & ~np.isfinite(pd.fixed)).sum())
med_ratio, p90_ratio = float(np.median(ratio)), float(np.percentile(ratio, 90))
stats = {r["pick"]: r for r in rows}

# %% [markdown]
# {{ reach }} of {{ len(points) }} holes are reachable; at {{ fixed_missing }} of them no branch
# is admissible at the fixed roll. The fixed roll's deflection is {{ med_ratio | .2f }}× the
# chosen roll's at the median and {{ p90_ratio | .2f }}× at the 90th percentile. All picks stay
# well inside the ±0.2 mm tolerance with this assumed stiffness: the worst admissible pick has
# a median of {{ stats['worst admissible']['median'] | .3f }} mm. The deflection scales as 1/K,
# so a softer arm scales every number in this section.

# %% [markdown]
# ### The panel as a drilling sequence
#
# A drilling program visits the holes in order (here in bands of height, alternately left to
# right and back). Chosen hole by hole, the roll and the branch may jump between neighbouring
# holes. `solve_drilling_panel` chooses them for the whole sequence by a dynamic programme over
# holes × (roll samples every 5° × branches): the cost is the joint motion between consecutive
# holes (each joint's change over its range, summed) plus 0.1 × the relative deflection excess
# over each hole's best candidate.

# %%
seq = S.panel_sequence(robot, points, normals, weight=0.1)
table([{"pick": r["pick"], "holes": r["holes"], "joint motion (ranges)": r["motion"],
        "joint motion (deg)": r["motion_deg"], "deflection median (mm)": r["median"],
        "deflection max (mm)": r["max"]} for r in seq], floatfmt=".4g")
seq_dp, seq_each = seq
motion_ratio = seq_each["motion"] / seq_dp["motion"]

# %% [markdown]
# The sequence moves the joints {{ motion_ratio | .1f }}× less than the hole-by-hole choice
# ({{ seq_dp['motion'] | .2f }} against {{ seq_each['motion'] | .2f }} joint ranges over the
# panel), for a median deflection of {{ seq_dp['median'] | .4f }} mm against
# {{ seq_each['median'] | .4f }} mm: both far inside the ±0.2 mm tolerance.

# %% [markdown]
# ## 3. Nominal kinematics on a robot whose kinematics deviate
#
# First the problem: the error the **nominal** closed form makes on a robot whose axes are
# tilted and whose offsets are moved. Then the calibrated solver (the nominal closed form's
# answer on each branch refined by Newton steps on the exact model).
# For each perturbed robot (seeded Gaussian tilts of every joint axis and offsets of every
# link), random joint vectors give true tool poses. The nominal closed form solves each pose,
# and the true robot's forward kinematics (`forward_pose`) drives the answer: the table gives
# the distance and the angle between the pose reached and the pose asked for.

# %%
kin_rows = []
for s_mm, s_mrad in SIGMAS:
    e = S.nominal_pose_errors(robot, S.perturbed_robot(robot, sigma_mm=s_mm, sigma_mrad=s_mrad, seed=1),
                              POSES, seed=2)
    p, a = S.summary_stats(e["position_mm"]), S.summary_stats(e["angle_mrad"])
    kin_rows.append({"offset std (mm)": s_mm, "tilt std (mrad)": s_mrad, "poses": p["n"],
                     "position median (mm)": p["median"], "position p90 (mm)": p["p90"],
                     "position max (mm)": p["max"], "angle median (mrad)": a["median"],
                     "angle max (mrad)": a["max"]})
table(kin_rows, floatfmt=".3g")

# %%
cal_rows = [{"offset std (mm)": s_mm, "tilt std (mrad)": s_mrad, **S.calibrated_recovery(
    robot, sigma_mm=s_mm, sigma_mrad=s_mrad, n=POSES, seed=4)} for s_mm, s_mrad in SIGMAS]
table([{"offset std (mm)": r["offset std (mm)"], "tilt std (mrad)": r["tilt std (mrad)"], "poses": r["poses"],
        "recovered": r["recovered"], "largest residual (mm)": r["max_res_mm"],
        "branches flagged not converged": f"{r['not_converged']} of {r['branches']}"} for r in cal_rows],
      floatfmt=".3g")

# %% [markdown]
# The calibrated solver recovers the generating joints on {{ 100 * cal_rows[0]['recovered'] | .1f }} %
# and {{ 100 * cal_rows[-1]['recovered'] | .1f }} % of the poses, with residuals of at most
# {{ max(r['max_res_mm'] for r in cal_rows) | .1e }} mm; a branch that does not converge (mostly
# one the nominal robot does not reach either) is flagged, never returned as an answer.

# %% [markdown]
# At 0.1 mm / 0.1 mrad the nominal closed form misses the asked pose by
# {{ kin_rows[0]['position median (mm)'] | .2f }} mm at the median and
# {{ kin_rows[0]['position max (mm)'] | .2f }} mm at worst: larger than the deflections of
# section 2 and a sizeable share of a ±0.2 mm tolerance. A drilling cell on identified
# kinematics needs the calibrated solver; the nominal closed form is its seed.

# %% [markdown]
# ## 4. The adjust loop on the robot
#
# The rig: five rangefinders 45 mm around the tool axis, 80 mm out along it, pointing back at
# the surface 6.8° inward, on the tool frame. Its calibration covariance is 0.004 mm per origin
# coordinate and 0.004° per direction tilt, and the reading noise is σ = 0.01 mm. The robot
# stands at a pose whose tool axis is 2° off the true normal of a flat skin through the tool
# point. Per trial a true rig is drawn from the calibration covariance and its readings get the
# noise. The tangent error e of the commanded drill axis against the true normal gives
# d² = eᵀ(T C Tᵀ)⁻¹e, with C the reported normal covariance. Inside the reported 1σ ellipse
# means d² ≤ χ²₂(0.6827) = 2.296; the coverage should be 0.683.

# %%
current = [10.0, 20.0, 10.0, 30.0, 50.0, 20.0]
study = S.adjust_study(robot, rig, current, tilt_deg=2.0, trials=ADJUST_TRIALS, seed=3)
first = study.first
table([{"joint": j, "current (deg)": cur, "command (deg)": first.joints[j], "1σ (deg)": first.std[j],
        "fraction within 1σ of the ideal": cov}
       for j, cur, cov in zip(robot.joints, current, study.joint_coverage)], floatfmt=".4f")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4.0))
x = np.linspace(0, 12, 200)
axes[0].hist(study.d2, bins=40, range=(0, 12), density=True, color="C0", alpha=0.6, label="d² of the trials")
axes[0].plot(x, chi2.pdf(x, 2), "k-", lw=1.2, label="χ² with 2 dof")
axes[0].axvline(2.2958, color="C3", ls="--", lw=1, label="1σ ellipse (2.296)")
axes[0].set_xlabel("d² (dimensionless)")
axes[0].set_ylabel("density")
axes[0].legend(fontsize=8)
axes[1].hist(study.angle_deg, bins=40, color="C2")
axes[1].yaxis.set_major_locator(plt.MaxNLocator(integer=True))
axes[1].set_xlabel("commanded drill axis to true normal (deg)")
axes[1].set_ylabel("trials")
for ax in axes:
    ax.grid(alpha=0.3)
fig.tight_layout()

# %%
cov_tol = 3 * np.sqrt(0.6827 * 0.3173 / len(study.d2))
angle_p95 = float(np.percentile(study.angle_deg, 95))

# %% [markdown]
# Over {{ len(study.d2) }} trials, {{ study.coverage | .3f }} of the commanded drill axes lie
# inside the reported 1σ ellipse (expected 0.683 ± {{ cov_tol | .3f }}, three binomial standard
# deviations). The mean d² is {{ study.d2.mean() | .2f }} (χ²₂: 2). The axis was
# {{ study.before_deg | .1f }}° off before the adjustment and is {{ np.median(study.angle_deg) | .4f }}°
# off at the median after it ({{ angle_p95 | .4f }}° at the 95th percentile); the reported RMS
# normal uncertainty is {{ first.uncertainty_deg | .4f }}°. The joints' reported 1σ cover
# their errors against the ideal command in {{ study.joint_coverage.min() | .2f }} to
# {{ study.joint_coverage.max() | .2f }} of the trials.

# %% [markdown]
# ## 5. The robot at a hole
#
# The arm at the chosen roll of section 1's hole, with the panel's holes and their normals: the
# 3-D view of `drillrivet view --machine irb6640 --holes holes.csv` (Drake's plant of the
# description, drawn in the page; drag to turn it, the slider replays the move from the zero
# pose). Below it, the same arm as the polyline of its joint points (base, joints 1–6, flange,
# tool point), in metres, with the panel's skin.

# %%
S.robot_view(robot, np.radians([c.joints[j] for j in robot.joints]), points, normals)

# %%
q = np.radians([c.joints[j] for j in robot.joints])
pts = S.joint_points(robot, q) / 1000.0
X, Y, Z = S.panel_surface()
fig = plt.figure(figsize=(9, 6.5))
ax = fig.add_subplot(projection="3d")
ax.plot_surface(X / 1000, Y / 1000, Z / 1000, color="0.8", alpha=0.5, linewidth=0)
ax.scatter(points[:, 0] / 1000, points[:, 1] / 1000, points[:, 2] / 1000, s=6, c="C0", label="holes")
ax.plot(pts[:-1, 0], pts[:-1, 1], pts[:-1, 2], "-o", color="C1", lw=3, ms=4, label="arm (joint points)")
ax.plot(pts[-2:, 0], pts[-2:, 1], pts[-2:, 2], "-", color="C3", lw=3, label="end effector")
tip, n0 = points[0] / 1000, normals[0]
ax.quiver(*tip, *(0.3 * n0), color="k", lw=1.5, label="drill axis (outward normal)")
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_zlabel("z (m)")
ax.set_xlim(0, 2.3)
ax.set_ylim(-0.8, 0.8)
ax.set_zlim(0, 2.3)
ax.set_box_aspect((2.3, 1.6, 2.3))
ax.view_init(elev=18, azim=-60)
ax.legend(fontsize=8, loc="upper left")
ax.set_title(f"IRB 6640 at hole 1: roll {c.roll_deg:.1f}°, branch {c.branch}")
fig.tight_layout()

# %% [markdown]
# ## Glossary
#
# | symbol | meaning |
# |---|---|
# | ψ | roll: the tool frame's rotation about the drill axis, from the first vector of the normal's tangent basis (deg) |
# | branch | one of the closed form's 8 solutions for a pose (shoulder, elbow, wrist signs) |
# | q, q5 | joint values; q5 the wrist's bending joint (deg) |
# | J | the geometric Jacobian at the tool point, base frame (m/rad, rad/rad) |
# | K | the joint stiffness, here the assumed diagonal 5e6, 5e6, 3e6, 1e6, 1e6, 5e5 N·m/rad |
# | w | the drilling thrust, 200 N along the drill axis at the tool point |
# | lateral deflection | the tool point's displacement normal to the drill axis under w, \|(J K⁻¹ Jᵀ w)⊥\| (mm) |
# | margin | the smallest distance of a joint to its limits (deg) |
# | fixed roll | ψ = 0° for every hole, the best admissible branch there |
# | worst admissible | the largest deflection over every admissible (roll, branch) sample of a hole |
# | offset std, tilt std | standard deviations of the perturbed robot's link offsets (mm) and joint-axis tilts (mrad) |
# | σ | standard deviation of a reading's white noise (mm) |
# | C | the reported covariance of the measured normal, base frame (rad²) |
# | T | the 2×3 tangent basis of the true normal |
# | e | T (a − n): the commanded drill axis a against the true normal n, in the tangent plane (rad) |
# | d² | eᵀ(T C Tᵀ)⁻¹e; χ²-distributed with 2 dof if C is right |
# | coverage | the fraction of trials with d² ≤ 2.296 (the 1σ ellipse); expected 0.683 |
# | ideal command | the drilling solution on the true hole and normal, roll nearest the current joints |

# %%
def verdict(ok: bool, yes: str, no: str) -> str:
    return yes if ok else no


covered = abs(study.coverage - 0.6827) <= cov_tol

# %% [markdown] tags=["summary"]
# ## Summary
#
# **Checked:** on an IRB 6640 with an offset drilling end effector, the roll's effect on the
# hole deflection under a 200 N thrust (assumed joint stiffness), the chosen roll against a
# fixed roll over a panel, the panel solved as one continuous sequence against hole by hole,
# the nominal closed form's error on a robot with deviating kinematics and the calibrated
# solver's recovery, and seed 001's posture adjustment with the rig on the robot's tool, from
# simulated readings.
#
# | check | verdict | key numbers |
# |---|---|---|
# | roll sweep of one hole | the roll matters | {{ n_branches }} branches reach it; deflection {{ lo_b | .4f }}–{{ hi_b | .4f }} mm; chosen {{ c.value | .4f }} mm at ψ = {{ c.roll_deg | .1f }}° |
# | chosen vs fixed roll, {{ reach }} holes | {{ verdict(med_ratio > 1, "the chosen roll deflects less", "no gain") }} | median {{ stats['chosen roll']['median'] | .4f }} against {{ stats['fixed roll 0°, best branch']['median'] | .4f }} mm ({{ med_ratio | .2f }}×, p90 {{ p90_ratio | .2f }}×); worst pick median {{ stats['worst admissible']['median'] | .3f }} mm; {{ fixed_missing }} holes unreachable at the fixed roll |
# | the panel as a sequence, {{ seq_dp['holes'] }} holes | {{ verdict(motion_ratio > 1, "the sequence moves less", "no gain") }} | joint motion {{ seq_dp['motion'] | .2f }} against {{ seq_each['motion'] | .2f }} ranges hole by hole ({{ motion_ratio | .1f }}×); deflection median {{ seq_dp['median'] | .4f }} against {{ seq_each['median'] | .4f }} mm |
# | nominal closed form, perturbed 0.1 mm / 0.1 mrad | needs the calibrated solver | median {{ kin_rows[0]['position median (mm)'] | .2f }} mm, max {{ kin_rows[0]['position max (mm)'] | .2f }} mm over {{ kin_rows[0]['poses'] }} poses |
# | nominal closed form, perturbed 0.5 mm / 0.5 mrad | needs the calibrated solver | median {{ kin_rows[-1]['position median (mm)'] | .2f }} mm, max {{ kin_rows[-1]['position max (mm)'] | .2f }} mm |
# | calibrated solver, 0.1 / 0.1 and 0.5 / 0.5 | {{ verdict(cal_rows[0]['recovered'] >= 0.995 and cal_rows[-1]['recovered'] >= 0.98, "recovers the joints", "falls short") }} | recovered {{ 100 * cal_rows[0]['recovered'] | .1f }} % and {{ 100 * cal_rows[-1]['recovered'] | .1f }} % of {{ cal_rows[0]['poses'] }} poses; residual ≤ {{ max(r['max_res_mm'] for r in cal_rows) | .1e }} mm |
# | adjust on the robot, {{ len(study.d2) }} trials | {{ verdict(covered, "the reported 1σ holds", "the reported 1σ does not hold") }} | coverage {{ study.coverage | .3f }} (0.683 ± {{ cov_tol | .3f }}); axis error median {{ np.median(study.angle_deg) | .4f }}° after a {{ study.before_deg | .1f }}° start |
