# %% [markdown]
# # 5 · The textile glove
#
# An assistive glove carries one articulated **textile actuator** per finger (notebook 3): bending
# segments over the joints, stiffened straight segments between them, all fed by one air supply, plus a
# plain bending actuator for the thumb. Designing it means choosing **one width** and every segment length
# so that, at the operating pressure, each finger reaches its grasp. This notebook designs the glove of
# `designs/glove.toml` (grasp of a 50.8 mm cylinder, large hand, Connolly 2018 Table B.1).
#
# **Units:** mm, kPa, degrees.
#
# ## The design rules (docs/physics.md §6, Connolly 2018, B.5)
#
# Requirements: width $W$ in 10–15 mm and as narrow as possible; the grasp reached at $P \le 240$ kPa;
# bending segments short enough to fit over the joints ($\le L_\max$ = 30 mm, a file assumption).
# Every bending segment shares the width, so they share the **bend per unit length**
# $\omega = \psi/L$ (notebook 3, independent of $L$) at the operating pressure $P_\text{op}$, and
#
# $$ L_\text{joint} = \frac{\psi_\text{joint}}{\omega}, \quad L_{s1} = L_1 - \tfrac{L_\text{MCP}}{2},\quad
#    L_{s2} = L_2 - \tfrac{L_\text{MCP}}{2} - \tfrac{L_\text{PIP}}{2},\quad
#    L_{s3} = L_3 - \tfrac{L_\text{PIP}}{2} - \tfrac{L_\text{DIP}}{2},\quad
#    L_{s4} = L_4 - \tfrac{L_\text{DIP}}{2}; $$
#
# straight segments under 8 mm are dropped (their neighbouring bending segments merge). A finger needs
# $\omega_\text{req} = \max_j \psi_j / L_\max$. The operating pressure is
# $P_\text{op}(W) = \min(P_\text{limit},\ m\,P_\text{crit}(W))$ with a ballooning margin $m = 0.95$.
# A wider actuator bends more at a given pressure but balloons earlier, so $\omega(W, P_\text{op}(W))$ is
# not monotone; softjax samples it over the width range, counts only ok (converged, stable) states, refines
# its true maximum and takes the **first** width where it reaches $\omega_\text{req}$, finished by Newton
# on the implicit derivative $d\omega/dW$, which also gives the sensitivities of the width to the
# requirement and the pressure limit (docs/physics.md §6.3).

# %%
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import softjax  # noqa: F401  (enables float64)
from softjax import glove
from softjax.glove import file as glove_file
from softjax.plots import glove as glove_plot

t_start = time.perf_counter()
plt.rcParams.update({"figure.dpi": 100})
DESIGNS = next(p for p in (Path("designs"), Path("../designs")) if p.is_dir())

# %%
spec = glove_file.load(DESIGNS / "glove.toml")
print(f"{spec.name}\n  pressure limit {spec.pressure_limit_kpa:g} kPa, width {spec.width_range_mm} mm, "
      f"L_max {spec.max_bending_length_mm:g} mm, min straight {spec.min_straight_length_mm:g} mm, "
      f"margin {spec.balloon_margin:g}, '{spec.definition}' pressure, shared width: {spec.shared_width}")
print(f"  textiles: top {spec.top!r}, bottom {spec.bottom!r}, T = {spec.thickness_mm:g} mm")
for f in spec.fingers:
    need, joint = glove.required_bend(f)
    print(f"  {f.name:7s} joints {dict(zip(f.joint_names, f.joint_angles_deg))}, links {f.link_lengths_mm} mm"
          f" -> ω_req = {need:.4f} °/mm ({joint})")

# %% [markdown]
# ## 1. How much can a width bend?
#
# The designer's $\omega(W, P_\text{op}(W))$ over the width range, against each finger's requirement. For
# this file (margin 0.95) it rises with $W$ as long as the 240 kPa limit governs; past the width where
# $0.95\,P_\text{crit}$ drops below 240 kPa it falls again (ballooning governs).

# %%
designer = glove.designer_for(spec)
W_kink = designer.kink()             # where 0.95 P_crit(W) = 240 kPa
W_grid = np.sort(np.r_[np.linspace(spec.width_range_mm[0], spec.width_range_mm[1], 11), W_kink])
pts = [designer.point(W) for W in W_grid]
fig, ax = plt.subplots(1, 2, figsize=(11, 3.6), layout="constrained")
ax[0].plot(W_grid, [p.omega_deg_per_mm for p in pts], "ko-", ms=4, label=r"$\omega(W, P_\mathrm{op}(W))$")
needs = {}
for f in spec.fingers:
    needs.setdefault(round(glove.required_bend(f)[0], 6), []).append(f.name)
for (need, who), c in zip(needs.items(), ("C0", "C2", "C3", "C4")):
    ax[0].axhline(need, color=c, ls="--", lw=1, label=f"{', '.join(who)} need{'s' if len(who) == 1 else ''}")
for a in ax:
    a.axvline(W_kink, color="0.5", ls=":", lw=1)
ax[0].annotate(f"kink W = {W_kink:.2f} mm", (W_kink, 1.45), xytext=(W_kink + 0.3, 1.45), fontsize=8)
ax[0].set(xlabel="width W [mm]", ylabel="bend per unit length ω [°/mm]",
          title="bend at the operating pressure")
ax[0].legend(fontsize=8)
ax[1].plot(W_grid, [p.critical_pressure_kpa for p in pts], "C3s-", label="ballooning P_crit (hoop)")
ax[1].plot(W_grid, [p.pressure_kpa for p in pts], "ko-", label="operating pressure P_op")
ax[1].axhline(spec.pressure_limit_kpa, color="k", ls=":", lw=1, label="pressure limit")
ax[1].set(xlabel="width W [mm]", ylabel="pressure [kPa]", title="pressures")
ax[1].legend(fontsize=8)
for a in ax:
    a.grid(alpha=0.3)
plt.show()

# %% [markdown]
# ## 2. Design the glove
#
# `glove.design_glove` finds each finger's narrowest width, gives every finger the widest of them (one
# sheet, `shared_width = true`) and lays the segments out.

# %%
t0 = time.perf_counter()
design = glove.design_glove(spec, designer=designer)
print(f"designed in {time.perf_counter() - t0:.1f} s; shared width W = {design.shared_width_mm:.3f} mm")
for f in design.fingers:
    segs = ", ".join(f"{s.name} {s.length_mm:.1f}" for s in f.layout.segments)
    drop = "; dropped " + ", ".join(f"{d.name} ({d.length_mm:.1f} mm)" for d in f.layout.dropped) \
        if f.layout.dropped else ""
    print(f"  {f.name:7s} own W {f.own.width_mm:.3f} mm, P {f.op.pressure_kpa:.0f} kPa, "
          f"ω {f.op.omega_deg_per_mm:.4f} °/mm: {segs} mm{drop}; tip error {f.layout.tip_error_mm:.1e} mm")
t = design.thumb
print(f"  thumb   {t.length_mm:g} mm bending actuator, bends {t.bend_deg:.1f}° "
      f"at {t.op.pressure_kpa:.0f} kPa")
gov = max(design.fingers, key=lambda f: f.own.width_mm)
print(f"\ngoverning finger: {gov.name} ({gov.governing_joint}); sensitivities of its width "
      "(implicit gradients): "
      f"dW/dω_req = {gov.own.dW_domega:.3f} mm per °/mm, dW/dP_limit = {gov.own.dW_dplimit * 1e3:.3f} µm/kPa")

# %% [markdown]
# In every finger the PIP and DIP bending segments come out so long that the straight segment between
# them would be shorter than 8 mm: it is dropped and the two merge into one "pip+dip" bending segment.
#
# ## 3. The actuators
#
# The cutting pattern of every actuator (flat, width × segment lengths) and their side views at the
# operating pressure; then the index finger over its target skeleton (grey band, joints MCP, PIP, DIP
# with their bend angles), and the thumb. The finger's caption names every number: the width W (mm), the
# operating pressure P and the ballooning pressure P_crit (kPa), the bend per length ω (°/mm), the
# dropped straight segment and the *tip closure*: the lengths added to (or, negative, taken from) the
# straight segments next to the merged bend so that the tip lands exactly on the target tip.

# %%
fig = glove_plot.plot_overview(design)
plt.show()

# %%
fig = glove_plot.plot_finger(design.fingers[0])
plt.show()

# %%
fig = glove_plot.plot_thumb(design.thumb)
plt.show()

# %% [markdown]
# ## 4. One width or one per finger?
#
# With `shared_width=False` each finger gets its own narrowest width (and a lower pressure where it has
# slack): the ring and little fingers could be narrower than the index and middle.

# %%
own = glove.design_glove(spec, shared_width=False, designer=designer)
fig, ax = plt.subplots(figsize=(6, 3.4), layout="constrained")
names = [f.name for f in own.fingers]
ax.bar(np.arange(len(names)) - 0.2, [f.op.width_mm for f in own.fingers], 0.4, label="own width")
ax.bar(np.arange(len(names)) + 0.2, [design.shared_width_mm] * len(names), 0.4, label="shared width")
ax.set_xticks(np.arange(len(names)), names)
ax.set(ylabel="width W [mm]", ylim=(9.5, 11.0), title="actuator width per finger")
ax.legend()
ax.grid(axis="y", alpha=0.3)
plt.show()

# %% [markdown]
# ## 5. The source's requirement: 2.07 °/mm at 240 kPa
#
# `[requirement_sets.source]` of the glove file (CLI: `--requirements source`) takes the source's design
# value (Connolly 2018, B.5) as the requirement, with no ballooning margin, and derives the longest bending
# segment by the source's rule $L_\max = \lceil \max\psi / \omega \rceil$. Here
# $\omega(W, 240\text{ kPa})$ peaks *before* the kink and falls steeply to it, where the state is no
# longer stable (grey: no ok state): the width search finds the first crossing, not the kink.

# %%
src = glove.design_glove(glove_file.load(DESIGNS / "glove.toml", requirements="source"))
om_max, W_max, _ = src.max_bend
print(f"W = {src.shared_width_mm:.4f} mm for 2.07 °/mm; maximum {om_max:.4f} °/mm at W = {W_max:.4f} mm, "
      f"kink {src.kink_mm:.4f} mm; L_max = {src.max_bending_length_mm:g} mm {src.joint_max_lengths_mm}")
fig = glove_plot.plot_width_curve(src)
plt.show()

# %%
print(f"notebook run time (this kernel): {time.perf_counter() - t_start:.0f} s")
