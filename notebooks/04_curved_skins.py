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
# # Normals of curved skins
#
# Seed 001 measures the normal of a curved aircraft skin by fitting a **plane** through the
# spots of its laser rangefinders. A drill needs the normal where the *tool axis* meets the
# skin. On a curved skin the two differ: the plane through the spots is tilted by the skin's
# curvature times the offset of the spots' centroid from the tool axis, plus the layout's own
# asymmetry. This report measures that bias on exact skins, then the curved model that removes it.
# It asks how a wrong CAD curvature propagates, and which head layouts cancel the bias.
#
# **Model.** `measure_normal(rig, L, curvature=...)` fits the osculating paraboloid at the
# tool point, n·(x−P) = −½(k₁(e₁·(x−P))² + k₂(e₂·(x−P))²). Its optional fourth-order term
# −½kₙ(n·(x−P))² makes spheres (`radius=`) and cylinders exact. The curvature is either given
# (from CAD) or fitted: isotropic with n ≥ 5 beams, full with n ≥ 7. Sign: k > 0 where the
# skin bends away from the rangefinders, as on the outside of a fuselage.
#
# **Method.** Every reading here comes from an *exact* ray–surface intersection: a sphere, a
# circular cylinder (generator at 0°, 45° and 90° to the head's first tangent axis), or a saddle
# (the hyperbolic paraboloid with k₁ = −k₂ = 1/R). No reading comes from the estimator's own model.
# The "bias" is the angle between the estimated normal and the true normal at the tool point,
# with noise-free readings. Lengths are in mm and angles in degrees (`calibration.curved_study`);
# the symbols are defined in the glossary at the end.

# %%
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from drillrivet.calibration import curved_study as S
from drillrivet.reports.figures import plot_layout_heatmap
from drillrivet.models.rig import load_rig
from drillrivet.reports.notebook import provenance_block, table

RADII = [500.0, 1000.0, 2000.0, 5000.0]   # skin radii of section 1's tables (mm)
rig = load_rig()                          # seed 001's four-beam head (Table 1)
seed = S.seed_head(rig)

# %% tags=["parameters"]
CURVE_RADII = 12                          # skin radii of section 1's plot (300 mm to 20 m)
BEAMS = [3, 4, 5, 6, 7, 8]                # numbers of beams n of the symmetric heads (section 2)
SLANTS = [0.0, 10.0, 15.0, 30.0]          # slant angles of the symmetric heads (deg)
SPOT_RADII = [20.0, 40.0, 60.0]           # spot radii of the symmetric heads (mm)

# %%
provenance_block(rig=rig)

# %% [markdown]
# ## 1. Seed 001's head: the plane-fit bias at R = 0.5, 1, 2, 5 m
#
# The head is the four-beam rig of seed 001's Table 1. Its tool axis comes from the *assumed*
# mounting (the rig file: the datum plane through the tool tip, normal to the tool axis),
# and the skin touches the tool tip at normal incidence. The columns give the plane fit's bias,
# the truncation error of the pure osculating paraboloid given the exact k₁, k₂ and d₁, and the
# error of the curved model with its kₙ term (exact for these shapes).

# %%
off = S.spot_offset_mm(seed)
rows = S.bias_table(seed, RADII)
COLUMNS = {"shape": "shape", "radius_mm": "R (mm)", "plane_bias_deg": "plane-fit bias (deg)",
           "paraboloid_error_deg": "paraboloid error (deg)", "curved_error_deg": "curved-model error (deg)"}


def labelled(rows, columns):
    """The rows with their columns renamed to the labels with units (display only); radii as
    whole millimetres (1000, not 1e+03)."""
    return [{columns.get(k, k): (int(round(v)) if k == "radius_mm" else v) for k, v in r.items()}
            for r in rows]


table(labelled(rows, COLUMNS), list(COLUMNS.values()), ".3g")

# %% [markdown]
# Spot centroid to tool axis: **{{ off | .1f }} mm**. This offset alone tilts the plane by
# ≈ offset/R: {{ np.degrees(off / 1000) | .2f }}° at R = 1 m.

# %% [markdown]
# The same head with its tool axis moved through the spots' centroid isolates the layout's own
# bias (its beams are nearly parallel, LR3 0.5° off the others and all 3.3° off the datum
# normal, and its spots are not symmetric):

# %%
rows_c = S.bias_table(S.recentred(seed), RADII)
table(labelled(rows_c, COLUMNS), list(COLUMNS.values()), ".3g")

# %%
fig, ax = plt.subplots(figsize=(11, 4.2))
Rs = np.geomspace(300, 20000, CURVE_RADII)
for head, lab, ls in ((seed, "seed 001, tool axis (assumed mounting)", "-"),
                      (S.recentred(seed), "seed 001, axis through the spots' centroid", "--"),
                      (S.symmetric_head(4, slant_deg=15, spot_radius=60), "symmetric 4 beams, 15°, 60 mm, 3° tilt", ":")):
    tilt = 3.0 if "symmetric" in lab else 0.0
    for shape, c in (("sphere", "C0"), ("cylinder 90 deg", "C1"), ("saddle", "C2")):
        sel = [s for s in S.SHAPES if s[0] == shape]
        b = [S.bias_table(head, [R], tilt_deg=tilt, shapes=sel)[0]["plane_bias_deg"] for R in Rs]
        ax.loglog(Rs, b, ls=ls, color=c, marker="o", ms=3, label=f"{shape}: {lab}")
ax.axhline(0.0148, color="k", lw=0.8, ls="-.", label="report 3's p95 budget 0.0148°")
ax.set_title("Plane-fit bias against skin radius (line style: head; colour: shape)")
ax.grid(True, which="both", alpha=0.3)
ax.set_xlabel("skin radius R (mm)")
ax.set_ylabel("plane-fit bias at the tool point (deg)")
ax.legend(fontsize=7, bbox_to_anchor=(1.02, 1.0), loc="upper left")
fig.tight_layout()

# %% [markdown]
# ## 2. Symmetric n-beam heads: number of beams, slant angle, spot radius
#
# Symmetric heads follow Sensors 2024, 24(7), 2059: n beams at equal azimuth steps, each
# slanted toward the axis by the slant angle, and spots on a circle of the spot radius on the
# tangent plane. The map gives the worst plane-fit bias over the six shapes and four tilt
# azimuths, at R = 1 m with the head tilted 3° off the normal (a realistic state before the
# adjustment), for every layout: one row per number of beams, one column per slant angle and
# spot radius.

# %%
ns, slants, spots = BEAMS, SLANTS, SPOT_RADII
lay = S.layout_table(ns, slants, spots, radius_mm=1000.0, tilt_deg=3.0)
LAYOUT = {"n": "n (beams)", "slant_deg": "slant (deg)", "spot_radius_mm": "spot radius (mm)",
          "sphere": "sphere (deg)", "cylinder 0 deg": "cylinder 0° (deg)", "cylinder 90 deg": "cylinder 90° (deg)",
          "saddle": "saddle (deg)", "worst_deg": "worst (deg)"}
fig = plot_layout_heatmap(lay, "worst_deg", label="worst plane-fit bias (deg)",
                          title="Worst plane-fit bias over six shapes and four azimuths (R = 1 m, 3° tilt)")
plt.show()

# %% [markdown]
# At normal incidence, a symmetric head centred on the tool axis (15° slant, 40 mm spots):

# %%
normal_incidence = S.layout_table([3, 4, 5], [15.0], [40.0], radius_mm=1000.0, tilt_deg=0.0)
table(labelled(normal_incidence, LAYOUT), list(LAYOUT.values()), ".3g")

# %%
even_normal = max(r["worst_deg"] for r in normal_incidence if r["n"] >= 4 and r["n"] % 2 == 0)
n5_normal = max(r["worst_deg"] for r in normal_incidence if r["n"] == 5)

# %% [markdown]
# With an even number of beams (n = 4 here) the bias vanishes to rounding
# ({{ even_normal | .1e }}°). With n = 5 and a slant it does not quite:
# {{ n5_normal | .1e }}°: an odd layout lacks the half-turn symmetry that cancels the
# residual of the slanted beams for even n.

# %%
def _pick(rows, **kw):
    return [r for r in rows if all(r[k] == v for k, v in kw.items())]


n3_20 = _pick(lay, n=3, slant_deg=0.0, spot_radius_mm=20.0)[0]["cylinder 90 deg"]
n3_60 = _pick(lay, n=3, slant_deg=0.0, spot_radius_mm=60.0)[0]["cylinder 90 deg"]
par = max(r["worst_deg"] for r in lay if r["n"] >= 4 and r["slant_deg"] == 0.0)
sl15 = [r["worst_deg"] / _pick(lay, n=r["n"], slant_deg=0.0, spot_radius_mm=r["spot_radius_mm"])[0]["worst_deg"]
        for r in lay if r["n"] >= 4 and r["slant_deg"] == 15.0]
display(Markdown(f"""
**Which layouts cancel the bias.** The sagitta of a quadric at azimuth φ on the spot circle is
−¼r²(k₁+k₂) − ¼r²(k₁−k₂)cos 2(φ−ψ). The plane fit takes up its first harmonic (cos φ, sin φ),
the constant goes into the point, and only the rest is left over. Over n equally spaced
azimuths, cos 2φ is orthogonal to the first harmonic for n ≥ 4. For n = 3, 2φ aliases onto −φ.
So:

* **n = 3** never cancels the cylinder and saddle terms. On the three spots cos 2φ = cos φ, so the
  plane tilts by ≈ r(k₁−k₂)/4 rad whatever the slant or tilt: {n3_20:.2f}° at r = 20 mm and
  {n3_60:.2f}° at r = 60 mm for a 1 m cylinder (r/4R = {np.degrees(20 / 4000):.2f}° and
  {np.degrees(60 / 4000):.2f}°), twice that on a saddle. Only spheres cancel.
* **n ≥ 4, symmetric and centred on the tool axis**: zero bias at normal incidence on every
  quadric for even n; for odd n a small slant-induced residual (n = 5: {n5_normal:.1e}°). With a tilt the spots move along the beams, the symmetry breaks, and a bias grows in
  proportion to the tilt. For parallel beams (slant 0°) it stays small: at most {par:.3f}° in the
  map (3° tilt, 1 m). A slant of 15° multiplies it by {min(sl15):.0f}–{max(sl15):.0f}, because
  the spots slide radially as the height changes.
* **An offset between the tool axis and the spots' centroid** adds a bias of offset × k
  (radians). This dominates seed 001's head under the assumed mounting (section 1).
"""))

# %% [markdown]
# ## 3. A wrong CAD curvature
#
# The curved model is given (1 + x/100) times the true curvature of a sphere and of a
# cylinder (head tilted 3°). The normal's error grows linearly in x, at about x % of the
# plane fit's bias: the curved model removes the bias in proportion to how well the curvature
# is known.

# %%
errs = [-20.0, -10.0, -5.0, 5.0, 10.0, 20.0]
wc = S.wrong_curvature_table(seed, RADII, errs)
WRONG = {"shape": "shape", "radius_mm": "R (mm)", "plane_bias_deg": "plane-fit bias (deg)",
         **{f"{x:+g} %": f"curvature {x:+g} %: error (deg)" for x in errs}}
table(labelled(wc, WRONG), list(WRONG.values()), ".3g")

# %% [markdown]
# ## 4. Reading noise against the layout (the quantity of Sensors 2024)
#
# This is the first-order RMS normal error from σ = 0.01 mm of white reading noise, on a flat
# skin at normal incidence, for symmetric heads.

# %%
noise = S.noise_table(ns, slants, spots, sigma=0.01)
fig = plot_layout_heatmap(noise, "rms_deg", label="RMS normal error (deg)", fmt=".3f",
                          title="RMS normal error from σ = 0.01 mm of reading noise (flat skin, normal incidence)")
plt.show()

# %% [markdown]
# ## 5. Comparison with Sensors 2024, 24(7), 2059
#
# *Source.* The search tool found only the paper's **abstract** (the MDPI page and two mirrors).
# Its figures, tables and body text were not available. The comparison below is limited to what
# the abstract states. Nothing else is attributed to the paper.
#
# 1. *Parametrisation.* The paper describes symmetric layouts by the number of sensors, the
#    slant angle and the spot radius. `curved_study.symmetric_head` uses the same three
#    parameters, plus a standoff.
# 2. *Error source.* The abstract's simulation considers **random sensor errors**. This report
#    adds the **systematic curvature bias** of the plane fit, which is missing from that list.
#    On a 1 m skin that bias exceeds the noise term of section 4 by orders of magnitude unless
#    the head is symmetric, n ≥ 4, centred on the tool axis, and near normal incidence.
# 3. *Spot radius.* The paper finds that a larger spot radius reduces the error. We agree for
#    noise: the RMS error falls as 1/r (section 4). For curvature the sign is opposite: every
#    bias term grows with r (sections 1–2), because the sagitta grows with r².
# 4. *Slant angle.* The paper finds that a larger slant angle "significantly" reduces the
#    error. In our model, at a *fixed spot radius*, slant only scales the noise term by cos θ
#    (−3 % at 15°, −13 % at 30°). It does not change it significantly. The paper's effect may
#    come from error sources the abstract does not name, or from geometry in which a larger
#    slant widens the spot circle; we cannot check which. On a curved, tilted skin, slant
#    *increases* the bias several- to tens-fold (section 2).
# 5. *Pyramid-like error region.* The abstract describes the error distribution as a
#    "pyramid-like region". We have nothing to compare with that shape without the paper's figures.

# %%
th = S.noise_table([3, 8], [15.0], [19.0], sigma=0.01)
b1 = _pick(lay, n=4, slant_deg=15.0, spot_radius_mm=20.0)[0]["worst_deg"]
display(Markdown(f"""6. *Threshold.* The paper reports an error below 0.05° with a slant ≥ 15° and a spot
   radius ≥ 19 mm. With σ = 0.01 mm our noise term at 19 mm and 15° is {th[1]['rms_deg']:.3f}° (n = 8)
   to {th[0]['rms_deg']:.3f}° (n = 3), which is consistent. The abstract does not give the sensor
   accuracy behind its number, so this is no quantitative check. With curvature, a 4-beam head with
   15° slant and 20 mm spots, tilted 3° on a 1 m skin, has a plane-fit bias of up to {b1:.3f}°.
   A 3-beam head with the same slant and spots has {_pick(lay, n=3, slant_deg=15.0, spot_radius_mm=20.0)[0]['worst_deg']:.2f}°."""))

# %% [markdown]
# ## 6. Recommendations for a cell designer

# %%
sph = {r["radius_mm"]: r["plane_bias_deg"] for r in rows if r["shape"] == "sphere"}
w10 = [r for r in wc if r["shape"] == "sphere" and r["radius_mm"] == 1000.0][0]
need = 0.01 / sph[1000.0] * 100
display(Markdown(f"""
1. **Never use the plane fit on a curved skin without checking the bias.** For seed 001's head as
   mounted here, a sphere gives {sph[5000.0]:.2f}° at R = 5 m and {sph[500.0]:.1f}° at R = 0.5 m
   (section 1), far above a 0.0148° budget. `drillrivet normal` and `adjust` now refuse such
   readings with "the readings fit no plane within the noise: a curved surface? pass curvature=".
2. **Pass the CAD curvature at the rivet** (`--radius R`, `--curvature K1 K2 D1X D1Y D1Z`). This
   removes the bias to the accuracy of the curvature: a CAD radius off by x % leaves x % of the
   plane bias (section 3: {w10['+10 %']:.3f}° for +10 % at R = 1 m). For a 0.01° residual with seed
   001's head at R = 1 m the curvature must be known to ≈ {need:.1f} %. Otherwise measure it.
"""))

# %% [markdown]
# 3. **Fit the curvature with 5 or more beams** (`--fit-curvature`) where CAD is uncertain. It
#    costs some noise: the fitted curvature's variance enters the normal's.
# 4. **Layout**: use n ≥ 4 beams (n = 3 cannot cancel cylinders or saddles), placed
#    symmetrically and **centred on the tool axis**. Use parallel or slightly slanted beams on
#    curved work (slant amplifies the tilt-induced bias), and a spot radius only as large as
#    the noise needs: noise falls as 1/r while curvature bias grows with r.
# 5. **Approach near normal incidence.** A centred symmetric head's residual bias grows with
#    the tilt. One re-measurement after the first adjustment removes most of it.

# %%
budget = 0.0148                                                    # report 3's p95 budget (deg)
seed_worst = max(r["plane_bias_deg"] for r in rows)
curved_worst = max(r["curved_error_deg"] for r in rows)
paraboloid_worst = max(r["paraboloid_error_deg"] for r in rows)
centred_worst = max(r["plane_bias_deg"] for r in rows_c)
n3_normal = max(r["worst_deg"] for r in normal_incidence if r["n"] == 3)
over_budget = sum(r["plane_bias_deg"] > budget for r in rows)


def verdict(ok: bool, yes: str, no: str) -> str:
    return yes if ok else no


# %% [markdown]
# ## Glossary
#
# | symbol | meaning |
# |---|---|
# | P | the tool point: where the tool axis meets the skin (mm) |
# | n | the skin's true unit normal at P; in the layout tables, **n** is the number of beams (count) |
# | e₁, e₂ | the principal directions of the skin at P (unit vectors in the tangent plane) |
# | k₁, k₂ | the principal curvatures along e₁ and e₂ (1/mm); k > 0 where the skin bends away from the rangefinders |
# | d₁ | the first principal direction e₁ as given to `--curvature K1 K2 D1X D1Y D1Z` (unit vector) |
# | kₙ | the fourth-order coefficient along n of the curved model; makes spheres and cylinders exact (1/mm) |
# | R | the skin's radius: sphere and cylinder radius, or 1/k₁ = −1/k₂ of the saddle (mm) |
# | L | the rangefinders' readings (mm) |
# | plane-fit bias | angle between the normal of the plane through the spots and n, noise-free readings (deg) |
# | paraboloid error | the same angle for the osculating paraboloid without kₙ, given the exact k₁, k₂, d₁ (deg) |
# | curved-model error | the same angle for the curved model with kₙ (deg) |
# | spot | where a beam meets the skin; spot centroid: their mean (mm) |
# | spot offset | distance from the spot centroid to the tool axis (mm) |
# | slant angle | angle by which each beam of a symmetric head leans toward the head's axis (deg) |
# | spot radius r | radius of the circle of spots of a symmetric head on the tangent plane (mm) |
# | tilt | angle between the head's axis and n before the adjustment (deg) |
# | φ, ψ | azimuth of a spot on the spot circle, and of e₁ (rad) |
# | cylinder 0°, 45°, 90° | circular cylinder whose generator is at that angle to the head's first tangent axis |
# | saddle | hyperbolic paraboloid with k₁ = −k₂ = 1/R |
# | x % | relative error of the CAD curvature given to the curved model (%) |
# | σ | standard deviation of a reading's white noise (mm) |
# | RMS normal error | first-order root-mean-square angle of the normal's error from σ (deg) |
# | p95 budget | report 3's 95th-percentile drilling-axis error of the recommended design at σ = 0.01 mm (deg) |

# %% [markdown] tags=["summary"]
# ## Summary
#
# **Checked:** the bias of the plane fit through the rangefinders' spots on exact curved skins
# (spheres, cylinders, saddles) for seed 001's head and for symmetric n-beam heads, the curved
# model that removes it, how a wrong CAD curvature propagates, and the reading noise against
# the layout (compared with the abstract of Sensors 2024, 24(7), 2059). No reading comes from
# the estimator's own model.
#
# | check | verdict | key numbers |
# |---|---|---|
# | plane fit, seed 001's head, R = 0.5–5 m | {{ verdict(over_budget == 0, "within report 3's budget", "exceeds report 3's budget") }} | sphere {{ sph[500.0] | .2f }}° at R = 0.5 m to {{ sph[5000.0] | .3f }}° at 5 m; {{ over_budget }} of {{ len(rows) }} cases over {{ budget }}°; spot offset {{ off | .1f }} mm |
# | curved model with the exact curvature | {{ verdict(curved_worst < 1e-6, "removes the bias", "leaves a bias") }} | largest error {{ curved_worst | .1e }}° (paraboloid without kₙ {{ paraboloid_worst | .2g }}°) |
# | same head, tool axis through the spots' centroid | layout bias remains | largest plane-fit bias {{ centred_worst | .3g }}° |
# | symmetric, centred, normal incidence (15°, 40 mm) | {{ verdict(even_normal < 1e-6, "no bias for n = 4", "bias for n = 4") }} | n = 4: {{ even_normal | .1e }}°; n = 5: {{ n5_normal | .1e }}°; n = 3: {{ n3_normal | .3f }}° |
# | n = 3 on a 1 m cylinder | never cancels | {{ n3_20 | .2f }}° at r = 20 mm, {{ n3_60 | .2f }}° at r = 60 mm |
# | symmetric n ≥ 4, 3° tilt, 1 m | bias grows with tilt and slant | parallel beams ≤ {{ par | .3f }}°; 15° slant × {{ min(sl15) | .0f }}–{{ max(sl15) | .0f }} |
# | wrong CAD curvature | error ∝ curvature error | +10 % at R = 1 m: {{ w10['+10 %'] | .3f }}°; a 0.01° residual needs the curvature to ≈ {{ need | .1f }} % |
# | noise, 15° slant, r = 19 mm, σ = 0.01 mm | consistent with the paper's < 0.05° | {{ th[1]['rms_deg'] | .3f }}° (n = 8) to {{ th[0]['rms_deg'] | .3f }}° (n = 3) |
