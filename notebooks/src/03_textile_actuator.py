# %% [markdown]
# # 3 · The textile bending actuator: volume path, two pressures, ballooning
#
# A flat textile actuator is two heat-sealed knit + TPU laminates: a **high-stretch** top layer (Raschel
# knit) and a **low-stretch** bottom layer (Tricot knit). Inflated, the top stretches more than the bottom
# and the actuator curls towards the bottom. Unlike the elastomer tubes, the textiles are strongly
# anisotropic (HGO law), and the actuator **balloons**: beyond a critical pressure there is no state on the
# loaded branch. This notebook traces the volume path, compares the two pressure definitions, finds the
# ballooning pressure and maps the bend over width × pressure.
#
# **Units:** mm, kPa, degrees.
#
# ## The model (docs/physics.md §4, Connolly 2018, B.4)
#
# Reference: a cylinder of inner radius $R_i = W/\pi$ ($W$ the flat chamber width), thickness $T = 0.6$ mm,
# length $L$; bottom textile on $\Theta\in[-\pi/2, \pi/2)$, top on $[\pi/2, 3\pi/2)$. Deformed: a torus
# segment of major radius ρ and tube radius $r_i$, outer-line length $l_t$, with the bottom taking a share
# $k$ of the circumference ($\theta = k\Theta$ on the bottom). The stretches are
#
# $$ \lambda_z(\theta) = \frac{l_t(\rho - r_i\cos\theta)}{(\rho + r_i)L}, \qquad
#    \lambda_\theta = k\frac{r_i}{R_i}\ (\text{bottom}),\ (2-k)\frac{r_i}{R_i}\ (\text{top}), \qquad
#    \lambda_r = \frac{1}{\lambda_\theta\lambda_z}, $$
#
# and each layer has $W = C(I_1 - 3) + \frac{k_1}{2k_2}\left(e^{k_2(I_4 - 1)^2} - 1\right)$ with its stiff
# direction along the hoop (top: course) or the axis (bottom: wale). The energy and the volume are
#
# $$ U = \frac{L(R_o^2 - R_i^2)}{2}\int W\,d\Theta, \qquad V = \frac{\pi r_i^2 l_t \rho}{\rho + r_i}. $$
#
# Equilibrium: $U$ stationary at fixed $V$, traced from $V = \pi R_i^2 L$ upward in the unknowns
# $(c, a, b, k) = (R_i/\rho,\ r_i/R_i,\ l_t/L,\ k)$. Two pressures:
#
# * **energy**: $P = dU/dV$, the Lagrange multiplier (work-conjugate; a state at $P$ is a stationary point
#   of $U - PV$);
# * **hoop** (the source's B.25):
#   $P = \frac{1}{2\pi}\sum_\text{layers}\int \sigma_{\theta\theta}\ln(r_o/r_i)\,d\Theta$.
#
# **Ballooning**: along the volume path $P$ reaches a first maximum; above it there is no state on the
# loaded branch. Only the energy maximum is a true stability limit. The bend angle is
# $\psi = l_t/(\rho + r_i)$.

# %%
import os
import time

import jax
import matplotlib.pyplot as plt
import numpy as np

import softjax  # noqa: F401  (enables float64)
from softjax import LimitPointError, maps, plots, textile
from softjax.core import units

t_start = time.perf_counter()
plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3})

# %% [markdown]
# ## 1. The volume path of a 20 mm wide, 110 mm long actuator
#
# `textile.make_params` takes user units (library textiles "top"/"bottom", $T$ = 0.6 mm);
# `textile.volume_path` (internal units, jittable) returns the states at
# $V/(\pi R_i^2 L)$ = 1 … 8, each with both pressures (MPa) and its stability under pressure control.

# %%
act = textile.make_params(width=20.0, length=110.0)
path = jax.jit(textile.volume_path, static_argnames="opts")(act)
v = np.asarray(path.v_ratio)
p_hoop, p_energy = np.asarray(units.mpa_to_kpa(path.p_hoop)), np.asarray(units.mpa_to_kpa(path.p_energy))
psi = np.degrees(np.asarray(path.psi))
stable = np.asarray(path.stable)
Pc_hoop = textile.critical_pressure_kpa(act, "hoop")
Pc_energy = textile.critical_pressure_kpa(act, "energy")
print(f"ballooning pressure: {Pc_hoop:.1f} kPa (hoop), {Pc_energy:.1f} kPa (energy)")
print(f"all states converged: {bool(np.all(path.converged))}; unstable under pressure control for "
      f"V/(πRi²L) in [{v[~stable].min():.3f}, {v[~stable].max():.3f}] (sampled), stable elsewhere")

# %%
fig, axs = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
axs[0].plot(v, p_energy, "C0-", label="energy  P = dU/dV")
axs[0].plot(v, p_hoop, "C1-", label="hoop (B.25)")
for Pc, c in ((Pc_energy, "C0"), (Pc_hoop, "C1")):
    axs[0].axhline(Pc, color=c, ls=":", lw=1)
axs[0].fill_between(v, 0, 1, where=~stable, color="0.85", transform=axs[0].get_xaxis_transform(),
                    label="unstable under pressure control")
axs[0].set(xlabel=r"volume $V/(\pi R_i^2 L)$ [-]", ylabel="pressure P [kPa]", title="pressure along the path")
axs[0].legend(fontsize=8, loc="lower right")
axs[1].plot(v, psi, "k-")
axs[1].fill_between(v, 0, 1, where=~stable, color="0.85", transform=axs[1].get_xaxis_transform())
axs[1].set(xlabel=r"volume $V/(\pi R_i^2 L)$ [-]", ylabel="bend angle ψ [°]", title="bend along the path")
ax2 = axs[1].twinx()
ax2.plot(v, path.ri_over_Ri, "C2--")
ax2.set_ylabel(r"radial expansion $r_i/R_i$ [-]", color="C2")
ax2.grid(False)
for P_, name, c, lab in ((p_energy, "energy", "C0", Pc_energy), (p_hoop, "hoop", "C1", Pc_hoop)):
    rising = np.cumprod(np.r_[True, np.diff(P_) > 0]).astype(bool)
    axs[2].plot(P_[rising], psi[rising], "-", color=c, label=f"{name}: up to {lab:.0f} kPa")
axs[2].set(xlabel="pressure P [kPa]", ylabel="bend angle ψ [°]", title="ψ(P) on the loaded branch")
axs[2].legend(fontsize=8)
fig.suptitle("Textile actuator W = 20 mm, L = 110 mm")
plt.show()

# %% [markdown]
# The pressure rises, flattens and falls: past the maximum the actuator **balloons** — it keeps inflating
# ($r_i/R_i$ rises steadily) while it *unbends*. The energy pressure is the one whose maximum coincides with
# the loss of stability (grey band: the state is no longer a minimum of $U - PV$); the hoop pressure runs
# ≈ 5 % below the energy pressure all along. To compare with the source use "hoop"; for stability
# statements, "energy". Far along the path the pressure rises again (the textiles stiffen exponentially),
# but that branch cannot be reached by raising the pressure: the engine reports no state above the first
# maximum.
#
# ## 2. States at a pressure, both definitions
#
# `textile.state` is the eager user-unit API: one state on the loaded branch, or a `LimitPointError` above
# the ballooning pressure.

# %%
for definition in ("hoop", "energy"):
    s = textile.state(act, 100.0, opts=textile.Options(definition=definition))
    print(f"{definition:6s} 100 kPa: ψ = {s.psi_deg:6.2f}° ({s.psi_per_L_deg_per_mm:.4f} °/mm), "
          f"ri/Ri = {s.ri_over_Ri:.3f}, ρ = {s.rho_mm:.1f} mm, k = {s.k:.4f}, "
          f"P_hoop = {s.p_hoop_kpa:.1f} kPa, P_energy = {s.p_energy_kpa:.1f} kPa, stable = {s.stable}")
try:
    textile.state(act, 150.0)
except LimitPointError as err:
    print("textile.state(act, 150 kPa):", err)

# %% [markdown]
# ## 3. Width × pressure: the design map
#
# Wider actuators bend more per unit length at a given pressure but balloon earlier. `maps.textile_map`
# sweeps the width against pressure (one volume path and limit point per width; here 11 × 16 states,
# "hoop" definition as in the source) and hatches the region without a state.

# %%
t0 = time.perf_counter()
tmap = maps.textile_map(np.linspace(10.0, 30.0, 11), np.linspace(0.0, 300.0, 16), progress=False)
seconds = time.perf_counter() - t0   # the map call's wall time, timed here
print(f"{tmap.meta['states']} states in {seconds:.1f} s (compilation included)")
fig = plots.plot_map(tmap, "psi_per_L", highlight=(20.0, 100.0, "W = 20 mm at 100 kPa"))
plt.show()

# %%
widths = tmap.x
crit_energy = np.array([textile.critical_pressure_kpa(textile.make_params(width=w), "energy")
                        for w in widths])
fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
ax.plot(widths, crit_energy, "C0o-", label="energy (stability limit)")
ax.plot(widths, tmap.limit_curve, "C1s-", label="hoop (source)")
ax.axhline(240.0, color="k", ls=":", lw=1, label="glove requirement: grasp at ≤ 240 kPa")
ax.set(xlabel="width W [mm]", ylabel="ballooning pressure [kPa]",
       title="Critical pressure vs width (L = 110 mm, T = 0.6 mm)")
ax.legend()
plt.show()

# %% [markdown]
# The ballooning pressure falls roughly like $1/W$ (the hoop stress at a pressure grows with the radius
# $R_i = W/\pi$); it does not depend on the length $L$ (docs/physics.md §4: $L$ drops out of the shape as a
# function of $V/(\pi R_i^2 L)$). This is why the glove (notebook 5) uses the narrowest widths that still
# bend enough.
#
# ## 4. Interactive: width and pressure → the actuator shape
#
# Side view in the bending plane: top (high-stretch) half in orange, bottom (low-stretch) half in blue, the
# undeformed flat-width cylinder dashed. With `ipywidgets` (not a softjax dependency) sliders redraw it; in
# a headless run (`SOFTJAX_STATIC=1`) or without ipywidgets, static panels are drawn instead.

# %%
def arc_line(s, y0, n=120):
    """Points (x, y) mm of the line at height y0 above the centre line of state ``s`` (TextileResult)."""
    if not np.isfinite(s.rho_mm):                       # straight (P = 0)
        return np.linspace(0.0, s.l_t_mm, n), np.full(n, y0)
    t = np.linspace(0.0, np.radians(s.psi_deg), n)
    return (s.rho_mm + y0) * np.sin(t), -s.rho_mm + (s.rho_mm + y0) * np.cos(t)


def draw_textile(ax, width, pressures, length=110.0):
    """Actuator side view (mm) at each pressure (kPa) in ``pressures``; states past ballooning listed."""
    params = textile.make_params(width=width, length=length)
    Ri = width / np.pi
    ax.add_patch(plt.Rectangle((0, -Ri), length, 2 * Ri, fill=False, ls="--", ec="0.5", lw=0.8))
    missing = []
    for P_, alpha in zip(pressures, np.linspace(0.35, 1.0, len(pressures))):
        try:
            s = textile.state(params, P_)
        except LimitPointError as err:
            missing.append(f"{P_:g}")
            crit = err.limit
            continue
        (xt, yt), (xm, ym), (xb, yb) = (arc_line(s, y0) for y0 in (s.ri_mm, 0.0, -s.ri_mm))
        ax.fill(np.r_[xt, xm[::-1]], np.r_[yt, ym[::-1]], color="C1", alpha=0.25 * alpha, lw=0)
        ax.fill(np.r_[xm, xb[::-1]], np.r_[ym, yb[::-1]], color="C0", alpha=0.25 * alpha, lw=0)
        ax.plot(xt, yt, color="C1", lw=1)
        ax.plot(xb, yb, color="C0", lw=1)
        ax.annotate(f"{P_:g}", (xm[-1], ym[-1]), fontsize=7, ha="center")
    title = f"W = {width:g} mm"
    if missing:
        title += f"\nballoons at {crit:.0f} kPa: no state at {', '.join(missing)} kPa"
    ax.set_title(title, fontsize=9)
    ax.set(aspect="equal", xlabel="x [mm]", ylabel="y [mm]")


try:
    if os.environ.get("SOFTJAX_STATIC"):
        raise ImportError("static mode requested")
    import ipywidgets as widgets

    def _show(width=20.0, pressure=100.0):
        fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
        draw_textile(ax, width, [pressure])
        plt.show()

    widgets.interact(_show, width=widgets.FloatSlider(value=20, min=10, max=30, step=1, description="W [mm]"),
                     pressure=widgets.FloatSlider(value=100, min=0, max=260, step=5, description="P [kPa]"))
except ImportError:
    fig, axs = plt.subplots(1, 3, figsize=(12, 4.4), layout="constrained", sharey=True)
    for ax, w in zip(axs, (12.0, 16.0, 20.0)):
        draw_textile(ax, w, [0.0, 60.0, 120.0, 180.0, 240.0])
    fig.suptitle("Textile actuators, L = 110 mm, at 0, 60, 120, 180, 240 kPa (labels: kPa; orange: top, "
                 "blue: bottom textile; dashed: undeformed)")
    plt.show()

# %%
print(f"notebook run time (this kernel): {time.perf_counter() - t_start:.0f} s")
