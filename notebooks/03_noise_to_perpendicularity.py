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
# # From rangefinder noise to hole perpendicularity
#
# The posture adjustment turns the end effector until the drilling axis lies along the
# measured surface normal. A hole's perpendicularity error is therefore the angle between the
# measured normal and the true one. Aircraft drilling commonly requires that angle to be
# within 0.5°. This report follows seed 001's four-beam head (Table 1) from the reading noise
# σ of the rangefinders, through the calibration on datum-plane poses, to that angle. It then
# finds the datum-plane design (number of poses, tilt, offsets) that meets a target with the
# fewest poses, and checks the recommendation with a seeded Monte Carlo of the Drake
# calibration.
#
# **Model.** To first order the normal's error is a zero-mean Gaussian vector in the surface's
# tangent plane. Its covariance is C = C_meas + C_cal. C_meas comes from the reading noise of
# the measurement itself and is fresh for every hole. C_cal comes from the calibration: each
# beam's five parameters carry the Cramér–Rao bound σ²(JᵀJ)⁻¹ of the design, mapped through the
# surface points onto the eigen-plane normal. The angle |δn| then has a Hoyt distribution. Its
# 95th percentile, over calibrations and holes, is the *drilling-axis error* used throughout
# (`calibration.design`). Both parts scale with σ, so the error is proportional to σ and the
# best design does not depend on it.
#
# **Assumptions.** The datum-plane poses are known exactly. The reading noise is white and
# Gaussian, with one σ for all beams. The spindle is aligned with the measuring head, so
# hand–eye errors are left out. The rangefinders read 10–60 mm and accept up to 30° of
# incidence; the paper gives neither, so replace both with your data sheet's values. Lengths
# are in mm and angles in degrees; the symbols are defined in the glossary at the end.

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from drillrivet.calibration import angles as A
from drillrivet.calibration import design as D
from drillrivet.calibration import identifiability as I
from drillrivet.calibration import optimise as O
from drillrivet.calibration import studies as ST
from drillrivet.calibration import sweeps as W
from drillrivet.calibration import example as ex
from drillrivet.reports.notebook import provenance_block, table

rig, nominal = ex.true_rig(), ex.nominal_rig()
TARGET = D.PERPENDICULARITY_DEG          # 0.5 deg
Q = A.QUANTILE                           # 95 %
SIGMA = ex.DEMO_NOISE                    # 0.01 mm, the noise assumed in notebook 02
example_planes = ex.design_planes(rig)

# %% tags=["parameters"]
PROGRESS = False        # True: tqdm progress bars (stderr) for the long runs, e.g. in Jupyter
MC_TRIALS = 1000        # Monte Carlo calibrations per check
SIGMAS = 60             # reading-noise values of the curves (section 2)
SURFACE_TILTS = 16      # surface tilts (section 3)
MAP_TILTS = 31          # plate tilts of the design map
MAP_OFFSETS = 26        # plate offsets of the design map
MAX_POSES = 25          # designs optimised for K = 6 .. MAX_POSES - 1 poses
POSE_STEP = 1           # every POSE_STEP-th K
OPT_GRID = 11           # grid points per dimension before SLSQP

# %%
provenance_block(rig=rig)

# %% [markdown]
# ## 1. The first-order model against a Monte Carlo
#
# This check uses the example's 11-pose design at σ = 0.01 mm. Each trial calibrates from the
# nominal rig with Drake on noisy readings, then measures the datum plane's normal from fresh
# noisy readings, once with the calibrated values and once with the true ones (a perfect
# calibration). The curves are the predicted distributions (`design.angle_cdf`).

# %%
mc1 = ST.monte_carlo(rig, example_planes, SIGMA, trials=MC_TRIALS, seed=0, nominal=nominal,
                    progress=PROGRESS)
m1 = D.design_metrics(rig, example_planes, SIGMA)
cov, bases = I.parameter_crb(rig, example_planes, SIGMA)[:2]
C_meas, C_cal = D.normal_covariances(rig, cov, bases, SIGMA)
r = np.linspace(0, 3 * m1.axis_error_deg, 200)
fig, ax = plt.subplots(figsize=(8, 3.8))
for x, C, c, lab in ((mc1["axis_error_deg"][:, 0], C_meas + C_cal, "C0", "calibrated (example design)"),
                     (mc1["floor_error_deg"][:, 0], C_meas, "C2", "perfect calibration")):
    ax.plot(np.sort(x), np.arange(1, len(x) + 1) / len(x), color=c, lw=1.5, drawstyle="steps-post",
            label=f"Monte Carlo, {lab}")
    ax.plot(r, A.angle_cdf(np.radians(r), C), color=c, ls="--", lw=1, label=f"first-order model, {lab}")
ax.axhline(Q, color="k", lw=0.8, ls=":")
ax.set_xlabel("drilling-axis error: angle between measured and true normal (deg)")
ax.set_ylabel("fraction of holes (CDF)")
ax.set_title(f"Measured normal on the datum plane, σ = {SIGMA} mm ({len(mc1['axis_error_deg'])} trials)")
ax.legend(fontsize=8, loc="lower right")
ax.grid(True, alpha=0.3)
plt.tight_layout()
plt.show()

# %%
q_mc, q_lo, q_hi = A.quantile_interval(mc1["axis_error_deg"][:, 0], Q)
f_mc, f_lo, f_hi = A.quantile_interval(mc1["floor_error_deg"][:, 0], Q)
table([{"normal measured with": "calibrated values (example design)",
        "predicted p95 (deg)": m1.axis_error_deg, "Monte Carlo p95 (deg)": q_mc,
        "MC 95 % interval (deg)": f"{q_lo:.4f}–{q_hi:.4f}",
        "predicted RMS (deg)": float(m1.normal_rms_deg[0]),
        "MC RMS (deg)": float(np.sqrt(np.mean(mc1["axis_error_deg"][:, 0] ** 2)))},
       {"normal measured with": "true values (perfect calibration)",
        "predicted p95 (deg)": m1.floor_max_deg, "Monte Carlo p95 (deg)": f_mc,
        "MC 95 % interval (deg)": f"{f_lo:.4f}–{f_hi:.4f}",
        "predicted RMS (deg)": float(np.degrees(np.sqrt(np.trace(C_meas)))),
        "MC RMS (deg)": float(np.sqrt(np.mean(mc1["floor_error_deg"][:, 0] ** 2)))}], floatfmt=".4f")

# %% [markdown]
# ## 2. Reading noise to perpendicularity
#
# Here the surface is the datum plane, the pose the head reaches when the adjustment is
# iterated until the measured normal is along the spindle. Since the error is proportional to
# σ, each design has a largest σ that still meets 0.5°. The uncalibrated curve uses the
# nominal values. It carries the fixed error of the two stated installation errors (notebook
# 02) and adds the noise to it.

# %%
sigmas = np.geomspace(1e-3, 1.0, SIGMAS)
bias = W.nominal_bias(rig, nominal)
six = D.make_design(6, 8.0, 10.0, rig)
curves = {"perfect calibration": [D.axis_error_deg(rig, None, s) for s in sigmas],
          "example design (11 poses)": [D.axis_error_deg(rig, example_planes, s) for s in sigmas],
          "6 poses, 8°, ±10 mm": [D.axis_error_deg(rig, six, s) for s in sigmas],
          "uncalibrated (nominal values)": [D.axis_error_deg(rig, None, s, bias=bias) for s in sigmas]}
fig, ax = plt.subplots(figsize=(8, 4.2))
for (lab, y), st, c in zip(curves.items(), ("-", "-", "--", "-."), ("C2", "C0", "C4", "C1")):
    ax.loglog(sigmas, y, st, color=c, label=lab)
ax.axhline(TARGET, color="k", lw=1.5, label="0.5° requirement")
ax.axhline(ex.angle_deg(ex.PRINTED_NORMAL_CALIBRATED, ex.PRINTED_NORMAL_NOMINAL), color="0.5", lw=1,
           ls=":", label="seed's claimed uncalibrated error")
ax.set_xlabel("reading noise σ (mm)")
ax.set_ylabel(f"drilling-axis error, p{100 * Q:g} (deg)")
ax.set_title("Perpendicularity error on the datum plane vs rangefinder noise")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %%
s_perfect = D.max_sigma_for(rig, None)
s_example = D.max_sigma_for(rig, example_planes)
s_six = D.max_sigma_for(rig, six)
err_example = D.axis_error_deg(rig, example_planes, SIGMA)
err_perfect = D.axis_error_deg(rig, None, SIGMA)
bias_deg = np.degrees(np.linalg.norm(bias))

# %% [markdown]
# At σ = {{ SIGMA }} mm the drilling-axis error is {{ err_example | .4f }}° with the example's
# calibration and {{ err_perfect | .4f }}° with a perfect one, {{ TARGET / err_example | .0f }}× inside
# 0.5°. The requirement holds up to σ = {{ s_example | .3f }} mm with the example's design and
# {{ s_six | .3f }} mm with six poses. Even a perfect calibration cannot go beyond
# {{ s_perfect | .3f }} mm. That limit is set by the four beams' baseline, not by the calibration.
# Without calibration the stated installation errors leave a fixed {{ bias_deg | .4f }}°. That is
# tolerable, but a head whose errors really produced the seed's 0.98° could never meet 0.5°.

# %% [markdown]
# ## 3. Where the calibration design matters: the surface away from the calibrated poses
#
# On the datum plane almost any identifiable design is good. Its poses straddle that plane,
# so each beam's surface point there is well determined even where its parameters are not.
# Before the adjustment, though, the head sees the surface tilted and at some other standoff.
# If the adjustment is made in one shot from that first measurement, the error there is the
# drilling-axis error. The plot uses `design.envelope`: surfaces tilted up to the given angle
# about 8 axes and shifted ±5 mm along the normal. It shows the worst p95 for three designs.

# %%
surf_tilts = np.linspace(0, 15, SURFACE_TILTS)
poor = D.make_design(11, 2.0, 0.0, rig)
fig, ax = plt.subplots(figsize=(8, 3.8))
for P, lab in ((example_planes, "example design (11 poses, 10°, ±10 mm)"), (six, "6 poses, 8°, ±10 mm"),
               (poor, "11 poses, 2°, no offset")):
    ax.semilogy(surf_tilts, [D.design_metrics(rig, P, SIGMA, surfaces=D.envelope(rig, t, 5.0)).axis_error_deg
                             for t in surf_tilts], "o-", ms=3, label=lab)
ax.semilogy(surf_tilts, [D.design_metrics(rig, P, SIGMA, surfaces=D.envelope(rig, t, 5.0)).floor_max_deg
                         for t in surf_tilts], "k--", lw=1, label="perfect calibration")
ax.set_xlabel("surface tilt from the datum plane (deg); standoff ±5 mm")
ax.set_ylabel(f"worst drilling-axis error, p{100 * Q:g} (deg)")
ax.set_title(f"Error before the adjustment, σ = {SIGMA} mm")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# A design with small tilts and no offsets calibrates the beams' points on the datum plane
# but not their directions. Its error grows quickly once the surface is tilted or shifted.
# From here on the objective is the worst p95 over the default envelope: tilts up to 5°
# about 8 axes, standoff 0 and ±5 mm, 27 surfaces. The map shows this objective over tilt and
# offset for a 12-pose design. Grey marks designs whose readings leave the 10–60 mm range or
# whose incidence exceeds 30°; without tilt (white) the design is not identifiable. The
# colour is the objective divided by its value for a perfect calibration, the price of the
# calibration.

# %%
S = D.envelope(rig)
tilt_grid = np.linspace(0, 30, MAP_TILTS)
off_grid = np.linspace(0, 25, MAP_OFFSETS)
g = W.sweep(rig, 12, tilt_grid, off_grid, SIGMA, surfaces=S)
floor = D.design_metrics(rig, example_planes, SIGMA, surfaces=S).floor_max_deg
val = np.where(g["feasible"] & (g["min_rank"] == 5), g["axis_error_deg"], np.nan)
fig, ax = plt.subplots(figsize=(8, 4.4))
ax.pcolormesh(off_grid, tilt_grid, np.where(g["feasible"], np.nan, 1.0), cmap="Greys", vmin=0, vmax=3,
              shading="nearest")
im = ax.pcolormesh(off_grid, tilt_grid, val / floor, shading="nearest", cmap="viridis", vmin=1.0, vmax=1.5)
fig.colorbar(im, ax=ax, extend="max",
             label=f"worst p{100 * Q:g} / perfect-calibration p{100 * Q:g} (ratio)")
best = np.unravel_index(np.nanargmin(val), val.shape)
ax.plot(off_grid[best[1]], tilt_grid[best[0]], "r*", ms=12, label="best grid point")
ax.set_xlabel("plate offset ± (mm)")
ax.set_ylabel("plate tilt (deg)")
ax.set_title(f"12-pose designs over the envelope, σ = {SIGMA} mm\n(grey: outside the measuring range; white: not identifiable)")
ax.legend(fontsize=8, loc="upper right")
plt.tight_layout()
plt.show()

# %% [markdown]
# The best designs lie on the boundary of the measuring range. A larger tilt separates
# direction from position better, but it spreads the four readings and leaves less room for
# the offsets, and the reverse holds for larger offsets.
#
# ## 4. The design optimised for each number of poses
#
# The objective is the worst 95th-percentile drilling-axis error over the envelope, from the
# design's CRB plus the measurement's reading noise. The readings must stay within
# 10–60 mm and the incidence within 30°. For each number of poses K, `design.optimise_design`
# scans the feasible region (tilts up to the largest feasible one, and offsets up to the
# largest feasible one at each tilt), then refines the three best points with SLSQP. In this
# family the smallest identifiable K is 6: three tilt axes, each at ±offset. Five poses in it
# have only two tilt axes, and their normals do not span 3-D.

# %%
study = O.optimise_design(rig, SIGMA, TARGET, n_poses=range(6, MAX_POSES, POSE_STEP), grid=OPT_GRID,
                          surfaces=S, progress=PROGRESS)
units = {"poses": "poses (count)", "max condition": "max condition (mixed mm/mm, mm/rad)"}
table([{units.get(k, k): v for k, v in r.items()} for r in study.rows()], floatfmt=".4f")

# %%
Ks = [c.n_poses for c in study.choices]
err = np.array([c.axis_error_deg for c in study.choices])
fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
a1.plot(Ks, err, "o-", label="optimised design")
a1.axhline(study.floor_deg, color="k", ls="--", lw=1, label="perfect calibration")
a1.set_xlabel("number of datum-plane poses K (count)")
a1.set_ylabel(f"worst drilling-axis error p{100 * Q:g} (deg)")
a1.set_title(f"Objective at σ = {SIGMA} mm")
for a in (a1, a2):
    a.xaxis.set_major_locator(plt.MaxNLocator(integer=True))
a1.grid(True, alpha=0.3)
a1.legend(fontsize=8)
a2.plot(Ks, TARGET * SIGMA / err, "o-", label="optimised design")
a2.axhline(TARGET * SIGMA / study.floor_deg, color="k", ls="--", lw=1, label="perfect calibration")
a2.set_xlabel("number of datum-plane poses K (count)")
a2.set_ylabel("largest σ meeting 0.5° (mm)")
a2.set_title("Noise each design tolerates for 0.5° (p95, envelope)")
a2.grid(True, alpha=0.3)
a2.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 5. Recommended design, checked by Monte Carlo
#
# The recommendation is the fewest poses whose optimised design meets the target at the
# operating noise. The table gives it for a range of σ. Because the error is proportional to
# σ, one optimisation serves every σ.

# %%
rec = study.recommended
sig_rows = []
for s in (0.001, SIGMA, 0.05, 0.1, 0.2, 0.3, 0.33, 0.35, 0.4):
    c = study.recommend_for(s)
    sig_rows.append({"σ (mm)": f"{s:g}", "poses (count)": c.n_poses if c else "none",
                     "tilt (deg)": c.tilt_deg if c else None, "offset ± (mm)": c.offset_mm if c else None,
                     f"worst p{100 * Q:g} (deg)": study.scaled_error_deg(c, s) if c else None,
                     "perfect calibration (deg)": study.floor_deg * s / SIGMA})
table(sig_rows, floatfmt=".4f")

# %%
s_max_rec = TARGET * SIGMA / rec.axis_error_deg
HARD = float(np.floor(100 * 0.95 * s_max_rec) / 100)     # noisy case: 95 % of what the design tolerates
plus_datum = "plus the datum plane " if rec.n_poses % 2 else ""

# %% [markdown]
# **Recommendation for {{ TARGET }}° at σ = {{ SIGMA }} mm: {{ rec.n_poses }} poses**, that is
# {{ rec.n_poses // 2 }} tilt axes at {{ rec.tilt_deg | .1f }}°, each with the plate at
# ±{{ rec.offset_mm | .1f }} mm {{ plus_datum }}(readings {{ rec.feasibility['min_reading_mm'] | .1f }}–{{ rec.feasibility['max_reading_mm'] | .1f }} mm).
# Its predicted worst-case p95 is {{ rec.axis_error_deg | .4f }}°, against {{ study.floor_deg | .4f }}°
# for a perfect calibration. The same design meets 0.5° up to σ = {{ s_max_rec | .3f }} mm. Extra
# poses mainly buy redundancy. With {{ rec.n_poses }} poses the calibration leaves
# {{ 4 * (rec.n_poses - 5) }} residual degrees of freedom to estimate σ and to spot a bad pose, and
# {{ study.choices[-1].n_poses }} poses would lower the error only to
# {{ study.choices[-1].axis_error_deg | .4f }}°. The Monte Carlo below checks the design at
# σ = {{ SIGMA }} mm and at a noisy σ = {{ HARD }} mm, close to its limit, on all {{ len(S) }}
# envelope surfaces.

# %%
checks = {}
for s in (SIGMA, HARD):
    checks[s] = (D.design_metrics(rig, rec.planes, s, surfaces=S),
                 ST.monte_carlo(rig, rec.planes, s, trials=MC_TRIALS, seed=1, nominal=nominal,
                               surfaces=S, progress=PROGRESS))
rows = []
for s, (m, out) in checks.items():
    w = m.worst_surface
    est, lo, hi = A.quantile_interval(out["axis_error_deg"][:, w], Q)
    rows.append({"σ (mm)": s, "trials (count)": len(out["axis_error_deg"]),
                 "failed calibrations (count)": out["failures"],
                 "predicted worst p95 (deg)": m.axis_error_deg, "Monte Carlo p95 there (deg)": est,
                 "MC 95 % interval (deg)": f"{lo:.4f}–{hi:.4f}",
                 "holes over 0.5° there (%)": f"{100 * np.mean(out['axis_error_deg'][:, w] > TARGET):.1f}",
                 "largest MC p95, any surface (deg)": float(np.quantile(out["axis_error_deg"], Q, axis=0).max())})
table(rows, floatfmt=".4f")

# %%
fig, ax = plt.subplots(figsize=(9, 3.8))
for j, (s, (m, out)) in enumerate(checks.items()):
    ratio, lo, hi = np.array([A.quantile_interval(out["axis_error_deg"][:, k], Q)
                              for k in range(len(S))]).T / m.axis_deg
    x = np.arange(len(S)) + 0.2 * (j - 0.5)
    ax.errorbar(x, ratio, yerr=[ratio - lo, hi - ratio], fmt="o", ms=3, capsize=2, color=f"C{j}",
                label=f"σ = {s} mm")
ax.axhline(1, color="k", lw=1)
ax.set_xlabel("envelope surface index (0–2: untilted at standoff 0/−5/+5 mm; then the same three per tilt axis)")
ax.set_ylabel("Monte Carlo p95 / predicted p95 (ratio)")
ax.set_title(f"The recommended {rec.n_poses}-pose design: Monte Carlo vs first-order model (95 % intervals)")
ax.grid(True, alpha=0.3)
ax.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %%
ratios = {s: np.quantile(out["axis_error_deg"], Q, axis=0) / m.axis_deg for s, (m, out) in checks.items()}
covered = {s: sum(lo <= p <= hi for p, (_, lo, hi) in zip(
    m.axis_deg, (A.quantile_interval(out["axis_error_deg"][:, k], Q) for k in range(len(S)))))
    for s, (m, out) in checks.items()}
pe = checks[HARD][1]["param_error"]
crb_std = checks[HARD][0].param_std
prm = np.sqrt(np.mean(pe ** 2, axis=0)) / crb_std
bias_std = np.abs(pe.mean(axis=0)) / crb_std

# %% [markdown]
# Over the {{ len(S) }} surfaces, the Monte Carlo p95 divided by the prediction spans
# {{ ratios[SIGMA].min() | .2f }}–{{ ratios[SIGMA].max() | .2f }} at σ = {{ SIGMA }} mm and
# {{ ratios[HARD].min() | .2f }}–{{ ratios[HARD].max() | .2f }} at σ = {{ HARD }} mm. The Monte Carlo's
# 95 % interval contains the prediction on {{ covered[SIGMA] }} and {{ covered[HARD] }} of the
# {{ len(S) }} surfaces. (The surfaces share their calibrations, so these counts are not
# independent trials.) At the noisy σ the calibration leaves its linear regime. The Monte Carlo
# RMS of the beam parameters is {{ prm.min() | .2f }}–{{ prm.max() | .2f }} times the CRB, and their
# mean errors reach {{ bias_std.max() | .2f }} CRB standard deviations. The least-squares estimate
# is biased there, so the CRB, a bound on unbiased estimators, need not hold for single
# parameters. The drilling-axis error is what the first-order model is used for, and the table
# above compares it directly.
#
# ## 6. From the normal to the axis commands: the 1σ of each axis
#
# `drillrivet adjust` measures the normal at the machine's current axes and carries the
# normal's covariance (reading noise and calibration) to every axis command through the closed
# form's Jacobian. At seed 000's example pose, with the head calibrated by the recommended
# design on simulated readings (σ = {{ SIGMA }} mm), a surface tilted 2° about x from the
# example's normal gives these commands and their standard deviations:

# %%
from drillrivet import solve
from drillrivet.application.adjust import adjust, simulate_readings
from drillrivet.calibration import calibrate
from drillrivet.models.machine import load_example, load_machine

example = load_example()
current = solve(example.point, example.normal).axes
cal_rec = calibrate(rec.planes, ex.simulate(rig, rec.planes, noise=SIGMA, seed=3), nominal).to_rig()
tilted = np.array([example.normal[0], example.normal[1] * np.cos(np.radians(2)) - example.normal[2] * np.sin(np.radians(2)),
                   example.normal[1] * np.sin(np.radians(2)) + example.normal[2] * np.cos(np.radians(2))])
L = simulate_readings(rig, current, example.point, tilted, noise=SIGMA, rng=np.random.default_rng(4))
adj = adjust(cal_rec, L, example.point, current, sigma=SIGMA)
true_axes = solve(example.point, tilted, current=current).axes
arm_mm = load_machine().lengths["l12"]      # POGO column spacing along x: the lever of B
table([{"axis": a, "unit": "deg" if a in ("A1", "A2", "B") else "mm", "command (mm or deg)": adj.axes[a],
        "for the true normal (mm or deg)": true_axes[a], "error (mm or deg)": adj.axes[a] - true_axes[a],
        "1σ (mm or deg)": adj.std[a]} for a in adj.axes], floatfmt=".4f")

# %%
fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.4))
lin = [a for a in adj.axes if a not in ("A1", "A2", "B")]
rot = ["A1", "A2", "B"]
a1.bar(lin, [adj.std[a] for a in lin], color="C0")
a1.set_ylabel("1σ of the command (mm)")
a1.set_title("linear axes")
a2.bar(rot, [adj.std[a] for a in rot], color="C1")
a2.set_ylabel("1σ of the command (deg)")
a2.set_title("rotary axes")
for a in (a1, a2):
    a.set_xlabel("axis")
    a.grid(True, axis="y", alpha=0.3)
fig.suptitle(f"Per-axis standard deviation of the adjustment (normal 1σ {adj.uncertainty_deg:.4f}° RMS)")
plt.tight_layout()
plt.show()

# %% [markdown]
# The normal's uncertainty, {{ adj.uncertainty_deg | .4f }}° RMS, becomes {{ adj.std['A2'] | .4f }}° on
# A2 and {{ adj.std['B'] | .4f }}° on B. The largest linear 1σ, {{ max(adj.std[a] for a in lin) | .3f }} mm,
# is on the POGO columns: B's uncertainty acts on them over their distance from the B axis
# (up to {{ arm_mm | g }} mm).
#
# ## Glossary
#
# | symbol | meaning |
# |---|---|
# | σ | standard deviation of a rangefinder reading's noise (mm) |
# | n, δn | the true surface normal and the error of the measured one (unit vector; rad inside, deg in tables) |
# | drilling-axis error | angle between the measured and the true normal: the hole's perpendicularity error if the adjustment aligns the spindle with the measurement (deg) |
# | p95 | 95th percentile over calibrations and holes |
# | C, C_meas, C_cal | 2 × 2 covariance of δn in the tangent plane (rad²): total, from the measurement's reading noise, from the calibration |
# | CRB | Cramér–Rao bound σ²(JᵀJ)⁻¹ of a beam's five parameters for a design |
# | J | the K × 5 Jacobian of a beam's readings on the K poses with respect to its parameters |
# | Hoyt distribution | distribution of the length of a 2-D zero-mean Gaussian vector with unequal variances |
# | K | number of datum-plane poses of a calibration design |
# | tilt, offset | the plate's tilt from the datum plane (deg) and its shift along its normal (± mm) in a design |
# | envelope | the set of surfaces (tilts up to 5° about 8 axes, standoffs 0 and ±5 mm) over which a design is judged |
# | SLSQP | the sequential least-squares programming optimiser (scipy) refining a design |
# | MC | Monte Carlo of the Drake calibration (seeded) |
# | X … B, A1, A2 | the axis commands of seed 000's machine (mm, deg); see report 1's glossary |

# %% [markdown] tags=["summary"]
# ## Summary
#
# **Checked:** how the rangefinders' reading noise and the calibration design propagate to the
# drilling-axis (perpendicularity) error against the {{ TARGET }}° requirement, a first-order
# model of it against a Monte Carlo of the Drake calibration, and the design that meets the
# requirement with the fewest poses.
#
# | check | verdict | key numbers |
# |---|---|---|
# | first-order model vs Monte Carlo (example design) | agrees | predicted p95 {{ m1.axis_error_deg | .4f }}°, Monte Carlo {{ q_mc | .4f }}° ({{ q_lo | .4f }}–{{ q_hi | .4f }}) |
# | error at σ = {{ SIGMA }} mm on the datum plane | meets 0.5° | {{ err_example | .4f }}° (perfect calibration {{ err_perfect | .4f }}°) |
# | largest σ meeting 0.5° | example design {{ s_example | .3f }} mm | perfect calibration {{ s_perfect | .3f }} mm; uncalibrated bias {{ bias_deg | .4f }}° |
# | recommended design | {{ rec.n_poses }} poses | {{ rec.tilt_deg | .1f }}° tilt, ±{{ rec.offset_mm | .1f }} mm; worst p95 over the envelope {{ rec.axis_error_deg | .4f }}° |
# | Monte Carlo of the recommendation | prediction inside the 95 % interval | on {{ covered[SIGMA] }} of {{ len(S) }} surfaces at σ = {{ SIGMA }} mm, {{ covered[HARD] }} at {{ HARD }} mm |
# | adjustment's 1σ per axis (example pose) | propagated | normal {{ adj.uncertainty_deg | .4f }}°, A2 {{ adj.std['A2'] | .4f }}°, B {{ adj.std['B'] | .4f }}°, largest linear {{ max(adj.std[a] for a in lin) | .3f }} mm |
