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
# # Rangefinder calibration (seed 001)
#
# Du Zhaocai (AVIC BAMTRI) measures the surface normal at a drilling point with four laser
# rangefinders. Their zero points and beam directions are calibrated from readings on a flat
# datum plate set in several poses (Sect. 1.2–1.3). The paper gives one example: four beams
# with two stated installation errors, the calibrated values (Table 1), and two normals. The
# normal from calibrated values is (0.545, 0.446, 0.710). The one from nominal values is
# (0.555, 0.453, 0.698), "1° from the actual normal".
#
# This report rebuilds that example, checks the 1° claim, shows which datum-plane designs
# determine the beams and how well, compares a Monte Carlo of the Drake calibration with the
# Cramér–Rao bound, and compares three outlier policies for the plane fit. Every number below
# comes from `drillrivet.calibration`, and `drillrivet calibrate --demo` prints the same
# example numbers. The beam model and the misprints it corrects are in `docs/seed001.md`.
# Lengths are in mm and angles in degrees; the symbols are defined in the glossary at the end.

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from drillrivet.calibration import design as D
from drillrivet.calibration import identifiability as I
from drillrivet.calibration import sweeps as W
from drillrivet.calibration import example as ex
from drillrivet.calibration import montecarlo as mc
from drillrivet.reports.figures import plot_rig
from drillrivet.reports.notebook import provenance_block, table

truth, nominal = ex.true_rig(), ex.nominal_rig()

# %% tags=["parameters"]
PROGRESS = False        # True: tqdm progress bars (stderr) for the long runs, e.g. in Jupyter
SWEEP_POINTS = 40       # installation errors per sweep (section 2)
SWEEP_AXES = 72         # tilt axes tried for LR3's worst case
DESIGN_TILTS = 26       # plate tilts of the design sweep (section 3)
MC_TRIALS = 1000        # Monte Carlo calibrations (section 4)
LOOP_TRIALS = 200       # trials of the printed outlier loop (section 5)
POLICY_TRIALS = 200     # trials per outlier fraction and policy

# %%
provenance_block(rig=truth)

# %% [markdown]
# ## The rangefinder head
#
# Four beams on the drilling effector, each with a zero point and a direction (Table 1), read
# their distances to the surface along the beam. The tool axis is the normal of the
# theoretical datum plane through the sensor origin; the tool tip T lies on that plane
# (`mounting: datum_plane_at_tool_tip` in `models/data/seed001_rig.yaml`). The figure is
# drawn from the rig description, in the tool frame.

# %%
fig = plot_rig(truth)
plt.show()

# %% [markdown]
# ## 1. The example reproduced
#
# The true rig is Table 1. The nominal rig is the design intent the text describes: LR4's
# zero point 0.1 mm farther from the datum plane, and LR3 parallel to the other beams. The
# paper does not print its datum-plane poses, so the example uses 11 poses of one plate: the
# datum plane at −10, 0 and +10 mm, and the plate tilted 10° about four axes at ±10 mm. The
# reading noise, 0.01 mm, is also an assumption. `example.reproduce()` calibrates from the
# nominal rig with Drake (SNOPT), then measures the datum plane's normal from four fresh
# readings, once with the calibrated values and once with the nominal ones. It is the same
# call as `drillrivet calibrate --demo`.

# %%
rep = ex.reproduce()                     # = drillrivet calibrate --demo (noise 0.01 mm, seed 1)
exact = ex.reproduce(noise=0.0)
cal = rep["calibration"]
std = cal.std_mm_deg                     # mm and degrees
rows = []
for i, name in enumerate(cal.names):
    (xt, yt, zt), (mt, nt, qt) = ex.TABLE1[name]
    mnq = -cal.directions[i]             # the seed's sign: (m, n, q) points away from the surface
    rows += [{"beam": name, "values": "calibrated", "x (mm)": cal.origins[i, 0],
              "y (mm)": cal.origins[i, 1], "z (mm)": cal.origins[i, 2],
              "m (cosine)": f"{mnq[0]:.4f}", "n (cosine)": f"{mnq[1]:.4f}", "q (cosine)": f"{mnq[2]:.4f}"},
             {"beam": "", "values": "± 1σ", "x (mm)": std[i, 0], "y (mm)": std[i, 1],
              "z (mm)": std[i, 2], "direction ± 1σ (deg)":
              f"{std[i, 3]:.3f}, {std[i, 4]:.3f}"},
             {"beam": "", "values": "Table 1", "x (mm)": xt, "y (mm)": yt, "z (mm)": zt,
              "m (cosine)": f"{mt:.3f}", "n (cosine)": f"{nt:.3f}", "q (cosine)": f"{qt:.3f}"}]
table(rows, ["beam", "values", "x (mm)", "y (mm)", "z (mm)", "m (cosine)", "n (cosine)", "q (cosine)",
             "direction ± 1σ (deg)"], floatfmt=".3f")

# %%
z_origin = np.abs(cal.origins - truth.origins) / std[:, :3]        # errors in units of their 1σ

# %% [markdown]
# The {{ len(rep['planes']) }} poses give readings of {{ rep['readings'].min() | .1f }}–{{ rep['readings'].max() | .1f }}
# mm. SNOPT converged ({{ cal.status }}, {{ 1e3 * cal.solve_time | .0f }} ms) with an RMS residual of
# {{ cal.rms | .4f }} mm against 0.01 mm of noise. The largest difference from Table 1 is
# {{ rep['calibrated_max_origin_error_mm'] | .3f }} mm in an origin coordinate and
# {{ rep['calibrated_max_direction_error_deg'] | .3f }}° in a direction. The largest origin error
# is {{ z_origin.max() | .1f }} times its own 1σ. The calibration's uncertainty, up to
# {{ std[:, :3].max() | .3f }} mm and {{ np.degrees(std[:, 3:].max()) | .3f }}°, is far coarser than
# Table 1's printed digits. On noise-free readings the calibration returns Table 1 to
# {{ exact['calibrated_max_origin_error_mm'] | .1e }} mm and {{ exact['calibrated_max_direction_error_deg'] | .1e }}°.

# %%
n_true = truth.datum_plane[:3]
normals = [("theoretical datum plane (truth)", n_true, 0.0, None, 6),
           ("measured, calibrated values", rep["normal_calibrated"], rep["calibrated_normal_error_deg"],
            rep["normal_calibrated_uncertainty_deg"], 6),
           ("measured, nominal values", rep["normal_nominal"], rep["nominal_normal_error_deg"], None, 6),
           ("seed 001, calibrated (printed)", ex.PRINTED_NORMAL_CALIBRATED,
            ex.angle_deg(ex.PRINTED_NORMAL_CALIBRATED, n_true), None, 3),
           ("seed 001, nominal (printed)", ex.PRINTED_NORMAL_NOMINAL,
            ex.angle_deg(ex.PRINTED_NORMAL_NOMINAL, n_true), None, 3)]
table([{"normal": name, "(a, b, c) (unit vector)": "(" + ", ".join(f"{x:.{nd}f}" for x in n) + ")",
        "angle to truth (deg)": err, "1σ (deg)": unc} for name, n, err, unc, nd in normals], floatfmt=".4f")

# %% [markdown]
# ## 2. The verdict on "1° if uncalibrated"

# %%
v = ex.verdict_numbers()
L_datum = ex.simulate(truth, truth.datum_plane[None])[0]
Q = truth.origins + L_datum[:, None] * truth.directions          # the four points on the datum plane
baselines = np.linalg.norm(Q[3] - Q[:3], axis=1)
beam_angle = max(ex.angle_deg(-u, truth.datum_plane[:3]) for u in truth.directions)

# %% [markdown]
# **Not reproducible from the stated installation errors.** On noise-free readings the nominal
# values give a normal {{ v['nominal_normal_error_deg'] | .4f }}° off. Over every tilt axis of
# LR3 and both signs of LR4's error the worst case is {{ v['worst_both_deg'] | .4f }}° (LR4's
# 0.1 mm alone: {{ v['worst_shift_only_deg'] | .4f }}°; LR3's 0.5° alone:
# {{ v['worst_tilt_only_deg'] | .4f }}°). That is {{ v['printed_nominal_error_deg'] / v['worst_both_deg'] | .0f }}×
# below the {{ v['printed_nominal_error_deg'] | .3f }}° between the two printed normals. A 1°
# error needs LR4's zero point {{ v['shift_for_1deg_mm'] | .2f }} mm off
# ({{ v['shift_for_1deg_mm'] / 0.1 | .0f }}× the stated 0.1 mm), or LR3 tilted
# {{ v['tilt_for_1deg_deg'] | .1f }}° ({{ v['tilt_for_1deg_deg'] / 0.5 | .0f }}× the stated 0.5°).
#
# Why the errors are small: only a point's error *normal to the surface* tilts the fitted
# plane. LR4's 0.1 mm acts over baselines of {{ baselines.min() | .0f }}–{{ baselines.max() | .0f }} mm
# to the other beams. LR3's 0.5° moves its point by {{ L_datum[2] * np.radians(0.5) | .2f }} mm,
# but almost entirely *along* the surface, because the beams are at most
# {{ beam_angle | .1f }}° from the normal. The paper's second normal must come from some other,
# unstated error.

# %%
sw = W.installation_error_sweep(truth, np.geomspace(0.01, 5, SWEEP_POINTS),
                                np.geomspace(0.1, 25, SWEEP_POINTS), axes=SWEEP_AXES)
fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
for ax, x, y, stated, need, lab in (
        (a1, sw["shifts_mm"], sw["shift_error_deg"], 0.1, v["shift_for_1deg_mm"], "LR4 zero-point error (mm)"),
        (a2, sw["tilts_deg"], sw["tilt_error_deg"], 0.5, v["tilt_for_1deg_deg"], "LR3 tilt error (deg)")):
    ax.loglog(x, y, color="C0", label="nominal values, worst case")
    ax.axhline(v["printed_nominal_error_deg"], color="C1", ls="--", lw=1, label="printed normals' difference")
    ax.axvline(stated, color="k", ls=":", lw=1, label="stated installation error")
    ax.plot([need], [1.0], "o", color="C3", ms=5, label=f"1° at {need:.3g}")
    ax.set_xlabel(lab)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
a1.set_ylabel("normal error, noise-free (deg)")
a1.set_title("Normal error with nominal values vs LR4's offset")
a2.set_title("… vs LR3's tilt (worst tilt axis)")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 3. Identifiability and conditioning versus the datum-plane design
#
# Each beam has five identifiable parameters: its zero point (3) and two direction angles (2).
# The seed's six-unknown Newton system of Eq. (21) is singular for every set of planes, because
# the length of the direction vector cannot be observed. The five parameters are determined
# when the beam's K × 5 reading Jacobian has full rank. `design.make_design(K, tilt, offset)`
# builds a family of designs: ⌊K/2⌋ tilt axes evenly spread in azimuth, the plate tilted about
# each and set at ±offset along its normal, and, for odd K, the datum plane itself. The table
# gives what the library's `check_design` says of some degenerate members.

# %%
cases = [("4 poses", D.make_design(4, 10, 10, truth)),
         ("5 poses (2 tilt axes + datum)", D.make_design(5, 10, 10, truth)),
         ("no tilt: 6 pure translations", D.make_design(6, 0, 10, truth)),
         ("6 poses, 10°, no offset (3 distinct planes)", D.make_design(6, 10, 0, truth)),
         ("6 poses, 10°, ±10 mm", D.make_design(6, 10, 10, truth)),
         ("the example's 11 poses", ex.design_planes(truth))]
table([{"design": name, "poses (count)": len(P), "Jacobian rank per beam (of 5)": str(d["ranks"].tolist()),
        "check_design": d["message"]} for name, P in cases for d in [I.diagnose(truth, P)]])

# %% [markdown]
# With full rank, the Jacobian's condition number and the Cramér–Rao bound (CRB) measure how
# well the beams are determined. The CRB is σ²(JᵀJ)⁻¹, with σ = 0.01 mm. The plots sweep the
# tilt and the offset of an 11-pose design. The condition number is the raw one, with columns
# in mm/mm and mm/rad, as `CalibrationResult.condition` reports it. Dotted segments are
# designs whose readings leave the assumed 10–60 mm measuring range.

# %%
tilts = np.linspace(0, 25, DESIGN_TILTS)
offsets = np.array([0.0, 2.5, 5.0, 10.0, 15.0])
g = W.sweep(truth, 11, tilts, offsets, ex.DEMO_NOISE)
m_ex = D.design_metrics(truth, ex.design_planes(truth), ex.DEMO_NOISE)
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
for b, off in enumerate(offsets):
    for ax, key in zip(axes, ("max_condition", "max_origin_std_mm", "max_tilt_std_deg")):
        y = np.where(g["min_rank"][:, b] == 5, g[key][:, b], np.nan)
        feas = np.where(g["feasible"][:, b], y, np.nan)
        ax.semilogy(tilts, y, color=f"C{b}", ls=":", lw=1)
        ax.semilogy(tilts, feas, color=f"C{b}", label=f"offset ±{off:g} mm")
for ax, val in zip(axes, (m_ex.condition.max(), m_ex.param_std[:, :3].max(), m_ex.param_std[:, 3:].max())):
    ax.plot([ex.DESIGN_TILT_DEG], [val], "k*", ms=9, label="the example's design")
    ax.set_xlabel("plate tilt (deg)")
    ax.grid(True, which="both", alpha=0.3)
axes[0].set_ylabel("largest condition number (mixed mm/mm, mm/rad)")
axes[0].set_title("Jacobian condition number")
axes[1].set_ylabel("largest origin CRB std (mm)")
axes[1].set_title("Origin uncertainty (σ = 0.01 mm)")
axes[2].set_ylabel("largest tilt CRB std (deg)")
axes[2].set_title("Direction uncertainty (σ = 0.01 mm)")
axes[0].legend(fontsize=8)
plt.tight_layout()
plt.show()

# %%
i10 = int(np.argmin(np.abs(tilts - 10)))

# %% [markdown]
# Without tilt the design is rank-deficient: rank {{ g['min_rank'][0, 1] }} with offsets,
# {{ g['min_rank'][0, 0] }} without. The tilt is what separates a beam's lateral position from
# its direction, and the offsets separate them further. At 10° the largest condition number is
# {{ g['max_condition'][i10, 0] | .0f }} without offsets and {{ g['max_condition'][i10, 3] | .0f }} at
# ±10 mm. The largest tilt std falls from {{ g['max_tilt_std_deg'][i10, 0] | .3f }}° to
# {{ g['max_tilt_std_deg'][i10, 3] | .3f }}°. A {{ tilts[1] | g }}° tilt leaves the parameters poorly
# determined (tilt std {{ g['max_tilt_std_deg'][1, 3] | .2f }}° at ±10 mm). Larger tilts and
# offsets are better until the readings leave the measuring range, which is the trade-off
# notebook 03 optimises.

# %% [markdown]
# ## 4. Monte Carlo of the Drake calibration against the Cramér–Rao bound
#
# Each trial adds fresh 0.01 mm noise to the example's readings, calibrates from the nominal
# rig with Drake, and measures the datum plane's normal from fresh noisy readings with the
# calibrated values (`montecarlo.run`, seeded). The normal's bound is the first-order
# propagation of the reading noise and the calibration CRB.

# %%
out = mc.run(trials=MC_TRIALS, seed=0, progress=PROGRESS)
lab = mc.PARAM_LABELS
units = ["mm", "mm", "mm", "deg", "deg"]
cols = ["beam"] + [f"{p} {w} ({u if w == 'CRB' else 'ratio'})" for p, u in zip(lab, units) for w in ("CRB", "MC/CRB")]
mc_rows = [{"beam": name, **{f"{p} CRB ({u})": out["crb"][i, k] for k, (p, u) in enumerate(zip(lab, units))},
            **{f"{p} MC/CRB (ratio)": out["ratio"][i, k] for k, p in enumerate(lab)}}
           for i, name in enumerate(out["names"])]
table(mc_rows, cols, floatfmt=".4f")

# %% [markdown]
# The table gives the CRB standard deviation and the ratio of the Monte Carlo RMS error to it,
# for each parameter (mm, or degrees for the tilts).

# %%
ratios = np.r_[out["ratio"].ravel(), out["normal_ratio"]]
band = 2 / np.sqrt(2 * out["trials"])              # ~2 std of an RMS estimated from T trials
fig, ax = plt.subplots(figsize=(11, 3.4))
ax.axhspan(1 - band, 1 + band, color="0.9", label=f"±2 sampling std ({out['trials']} trials)")
ax.axhline(1, color="k", lw=1)
for k in range(5):
    ax.plot(np.arange(4) * 5 + k, out["ratio"][:, k], "o", color=f"C{k}", label=lab[k])
ax.plot([20], [out["normal_ratio"]], "s", color="k", label="normal angle")
ax.set_xticks(list(np.arange(4) * 5 + 2) + [20], list(out["names"]) + ["normal"])
ax.set_ylabel("MC RMS / CRB (ratio)")
ax.set_xlabel("beam (five parameters each), and the measured normal")
ax.set_title(f"Drake calibration vs the Cramér–Rao bound (σ = {out['sigma_mm']} mm, "
             f"{out['trials']} trials)")
ax.legend(fontsize=8, ncol=7, loc="upper center", bbox_to_anchor=(0.5, -0.2))
plt.tight_layout()
plt.show()
inside = int(np.sum(np.abs(ratios - 1) <= band))

# %% [markdown]
# The {{ len(ratios) }} ratios lie in {{ ratios.min() | .3f }}–{{ ratios.max() | .3f }}, and {{ inside }} of
# them fall within the ±{{ band | .3f }} band that sampling alone explains at two standard
# deviations. About 95 % would fall inside if the calibration attained the bound. The normal's
# RMS error is {{ out['normal_rms_deg'] | .4f }}° against a bound of {{ out['normal_crb_deg'] | .4f }}°
# (ratio {{ out['normal_ratio'] | .3f }}), although each tilt is uncertain to
# {{ out['crb'][:, 3:].min() | .2f }}–{{ out['crb'][:, 3:].max() | .2f }}°. A beam's lateral origin and
# its tilt are strongly correlated, so the point where it meets a surface at the datum distance
# is much better known than either parameter.

# %% [markdown]
# ## 5. Outlier policies of the plane fit
#
# The datum plane (Sect. 1.1) is fitted to measured points with the eigenvalue method. The
# seed removes outliers with the loop of Eq. (16): *absolute* distances dᵢ, their standard
# deviation about their own mean, and every dᵢ > 2σ dropped, repeated until none is dropped.
# `fit_plane` offers this loop (`seed`), the conventional signed-residual 3σ rejection
# (`ksigma`) and RANSAC (`ransac`). The first table shows the printed loop on clean Gaussian
# data (0.01 mm, points uniform on a 100 × 100 mm patch, no outliers).

# %%
loop = [W.printed_loop_study(n, trials=LOOP_TRIALS, seed=0) for n in (20, 100, 1000)]
table([{"points (count)": s["n_points"], "first-round drop (%)": f"{100 * s['first_round_drop']:.1f}",
        "runs ending with < 3 points (%)": f"{100 * s['error_fraction']:.1f}",
        "kept otherwise, median / max (points)": f"{s['median_kept']:.0f} / {s['max_kept']:.0f}",
        "rounds, median (count)": s["median_rounds"], "3σ policy keeps, median (points)": s["ksigma_median_kept"]}
       for s in loop], floatfmt=".0f")

# %%
from scipy.stats import norm

k_half = 2 * np.sqrt(1 - 2 / np.pi)          # 2 std of |r| for r ~ N(0, 1): the printed threshold

# %% [markdown]
# For Gaussian residuals the dᵢ = |rᵢ| are half-normal, so their 2σ is only {{ k_half | .3f }}
# times the noise. The first round therefore drops {{ 100 * 2 * norm.sf(k_half) | .1f }} % of
# perfectly good points, as measured above. Each later round cuts again. Most runs end in a
# `DegenerateFitError` (fewer than three points left), and the rest keep three to five points.
# Next, all four policies on the same points (100 per trial) with a growing share of gross
# outliers: perpendicular offsets of 0.1–2 mm, either sign.

# %%
study = W.policy_study(fractions=(0.0, 0.05, 0.2, 0.4), n_points=100, trials=POLICY_TRIALS, seed=0,
                       progress=PROGRESS)
table([{"outliers (%)": f"{100 * r['outliers']:.0f}", "policy": r["policy"],
        "median error (deg)": r["median error (deg)"], "p95 error (deg)": r["p95 error (deg)"],
        "fits failed (%)": f"{100 * r['failed']:.1f}", "median points kept (points)": f"{r['median kept']:.0f}",
        "outliers kept (%)": f"{100 * r['outliers kept']:.1f}",
        "good points dropped (%)": f"{100 * r['good points dropped']:.1f}"} for r in study],
      floatfmt=".4f")

# %%
fr = sorted({r["outliers"] for r in study})
fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
for j, p in enumerate(("none", "seed", "ksigma", "ransac")):
    rr = [r for r in study if r["policy"] == p]
    a1.semilogy([100 * r["outliers"] for r in rr], [r["median error (deg)"] for r in rr], "o-",
                color=f"C{j}", label=p)
    a1.semilogy([100 * r["outliers"] for r in rr], [r["p95 error (deg)"] for r in rr], "--",
                color=f"C{j}", lw=1)
    a2.plot([100 * r["outliers"] for r in rr], [100 * r["failed"] for r in rr], "o-", color=f"C{j}", label=p)
a1.set_xlabel("outliers (% of points)")
a1.set_ylabel("normal error (deg)")
a1.set_title("Normal error of the fits that succeed: median, p95 (dashed)")
a1.grid(True, which="both", alpha=0.3)
a1.legend(fontsize=8)
a2.set_xlabel("outliers (% of points)")
a2.set_ylabel("fits that fail (%)")
a2.set_title("Fits ending in a DegenerateFitError")
a2.grid(True, alpha=0.3)
a2.legend(fontsize=8)
plt.tight_layout()
plt.show()

# %%
get = {(r["outliers"], r["policy"]): r for r in study}
none0, ks0, seed0 = (get[0.0, p]["median error (deg)"] for p in ("none", "ksigma", "seed"))

# %% [markdown]
# On clean data the plain fit and the 3σ policy agree (median {{ none0 | .4f }}° and
# {{ ks0 | .4f }}°). The printed loop fails in {{ 100 * get[0.0, 'seed']['failed'] | .0f }} % of the
# fits, and where it succeeds its median error is {{ seed0 | .4f }}°, {{ seed0 / none0 | .1f }} times
# the plain fit's, because it keeps a handful of points. With 20 % outliers the plain fit is off
# by {{ get[0.2, 'none']['median error (deg)'] | .3f }}°. The 3σ policy
# ({{ get[0.2, 'ksigma']['median error (deg)'] | .4f }}°) and RANSAC
# ({{ get[0.2, 'ransac']['median error (deg)'] | .4f }}°) stay near the clean level, keeping
# {{ 100 * get[0.2, 'ksigma']['outliers kept'] | .1f }} % and {{ 100 * get[0.2, 'ransac']['outliers kept'] | .1f }} %
# of the outliers. At 40 % the 3σ policy keeps {{ 100 * get[0.4, 'ksigma']['outliers kept'] | .0f }} %
# of them (median error {{ get[0.4, 'ksigma']['median error (deg)'] | .3f }}°), while RANSAC keeps
# {{ 100 * get[0.4, 'ransac']['outliers kept'] | .1f }} % ({{ get[0.4, 'ransac']['median error (deg)'] | .4f }}°).
# Use `ksigma` for clean or lightly contaminated plates, RANSAC when gross outliers may be
# frequent, and not the printed loop.

# %% [markdown]
# ## Glossary
#
# | symbol | meaning |
# |---|---|
# | LR1–LR4 | the four laser rangefinders (beams) of the head |
# | zero point, origin (x, y, z) | where a beam's reading is 0, in the sensor-head frame (mm) |
# | u, (m, n, q) | a beam's unit direction; drillrivet's u points toward the surface, seed 001's (m, n, q) away from it, u = −(m, n, q) |
# | L, Lᵢ | a reading: the distance along the beam from its zero point to the surface (mm) |
# | (a, b, c, d) | a plane n·x = d: unit normal (a, b, c) and offset d (mm), in the sensor-head frame |
# | datum plane | the theoretical plane through the tool tip normal to the tool axis; the plate set in K poses for calibration |
# | K | number of datum-plane poses of a calibration design |
# | tilt1, tilt2 | the two small rotations (rad inside, deg in tables) of a beam's direction that are identifiable |
# | σ | standard deviation of a reading's noise (mm; 0.01 mm assumed) |
# | J | the K × 5 Jacobian of a beam's readings with respect to its five parameters |
# | CRB | Cramér–Rao bound σ²(JᵀJ)⁻¹: the smallest covariance of an unbiased estimate |
# | MC | Monte Carlo: repeated simulated calibrations with fresh noise (seeded) |
# | dᵢ, rᵢ | absolute and signed distance of point i to a fitted plane (mm) |
# | ksigma, ransac, seed, none | outlier policies of `fit_plane`: k-σ rejection of signed residuals, RANSAC, the printed loop of Eq. (16), no rejection |
# | SNOPT | the sparse nonlinear optimiser used through Drake's `MathematicalProgram` |

# %% [markdown] tags=["summary"]
# ## Summary
#
# **Checked:** seed 001's rangefinder calibration rebuilt from its Table 1, its "1° if
# uncalibrated" claim, which datum-plane designs determine the beams, the Drake calibration
# against the Cramér–Rao bound, and three outlier policies of the plane fit.
#
# | check | verdict | key numbers |
# |---|---|---|
# | example reproduced (noise 0.01 mm, 11 poses) | Table 1 recovered within its uncertainty | largest errors {{ rep['calibrated_max_origin_error_mm'] | .3f }} mm, {{ rep['calibrated_max_direction_error_deg'] | .3f }}°; noise-free {{ exact['calibrated_max_origin_error_mm'] | .1e }} mm, {{ exact['calibrated_max_direction_error_deg'] | .1e }}° |
# | normal with calibrated values | agrees with the truth | {{ rep['calibrated_normal_error_deg'] | .4f }}° off (1σ {{ rep['normal_calibrated_uncertainty_deg'] | .4f }}°) |
# | "1° if uncalibrated" | not reproducible | stated errors give {{ v['nominal_normal_error_deg'] | .3f }}° (worst {{ v['worst_both_deg'] | .3f }}°); 1° needs {{ v['shift_for_1deg_mm'] | .2f }} mm or {{ v['tilt_for_1deg_deg'] | .1f }}° |
# | Drake calibration vs CRB | attains the bound | MC/CRB ratios {{ ratios.min() | .2f }}–{{ ratios.max() | .2f }}; {{ inside }} of {{ len(ratios) }} within sampling |
# | printed outlier loop (Eq. 16) | erodes clean data | drops {{ 100 * 2 * norm.sf(k_half) | .1f }} % in round 1; fails in {{ 100 * get[0.0, 'seed']['failed'] | .0f }} % of clean fits |
# | outlier policies at 20 % outliers | ksigma and RANSAC work | {{ get[0.2, 'ksigma']['median error (deg)'] | .4f }}° and {{ get[0.2, 'ransac']['median error (deg)'] | .4f }}° vs {{ get[0.2, 'none']['median error (deg)'] | .3f }}° unprotected |
