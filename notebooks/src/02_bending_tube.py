# %% [markdown]
# # 2 · The fibre-reinforced bending tube: κ(P) and fitting μ̄
#
# Make one side of a fibre-reinforced tube strain-limited (a stiffer elastomer or an inextensible
# layer) and pressure bends it towards that side. This notebook computes the curvature–pressure curve
# κ(P), the bend angle and the top/bottom line lengths of a segment (what a multi-segment design
# needs), maps κ over fibre angle × pressure, and **fits the effective modulus μ̄** to (synthetic)
# measured data by least squares through the differentiable forward model.
#
# **Units:** mm, kPa, degrees (the fibre angle from the hoop direction); internally mm, MPa, rad.
#
# ## The model (docs/physics.md §3, Connolly 2018, A.4.3)
#
# No radial expansion, no twist, $\sigma_{rr} = 0$; the deformation is $\mathbf F = \mathrm{diag}(1/\lambda_z,
# 1, \lambda_z)$ with $\lambda_z$ varying over the cross-section. A point at radius
# $\rho\in[R_i, R_o]$ and angle $\varphi$ ($\varphi = 0$ on the strain-limited side) stretches by
#
# $$ \lambda_z = 1 + \kappa\, d, \qquad d = R_i\cos\bar\varphi - \rho\cos\varphi , $$
#
# with κ the bend per unit length of the neutral line (rad/mm) and $\bar\varphi = 35°$ the neutral-axis angle.
# The axial stress is $\sigma_{zz} = \mu(\lambda_z^2 - \lambda_z^{-2})$ in the elastomer plus the fibre term
# $c_2 E(\sqrt{I_4}-1)/\sqrt{I_4}\,\lambda_z^2\sin^2\alpha$ in the fibre layer
# ($I_4 = \cos^2\alpha + \lambda_z^2\sin^2\alpha$). Moment balance between the wall and the pressure on the
# end cap:
#
# $$ M_\mathrm{mat}(\kappa) = \int_{-\pi}^{\pi}\!\int \frac{\sigma_{zz}}{\lambda_z}\, d\,\rho\,d\rho\,d\varphi
#  \;=\; M_\mathrm{cap}(P)
#  = 2PR_i^2\int_0^\pi \sin^2\varphi\,\bigl|R_i\cos\bar\varphi - R_i\cos\varphi\bigr|\,d\varphi . $$
#
# $P(\kappa)$ is explicit (the "inverse model"); κ(P) is a scalar root solve. The source replaces the two
# elastomers by one fitted **effective modulus μ̄ = 78 kPa** ($R_i = 6.35$, $R_o = 8.35$ mm). A segment of
# initial length $l_0$ bends by $\psi = \kappa l_0$; its top line ($\varphi = \pi$, $\rho = R_i$) has length
# $l_0 + R_i\psi(\cos\bar\varphi + 1)$ and its bottom line $l_0 - R_i\psi(1 - \cos\bar\varphi)$.

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

import softjax  # noqa: F401  (enables float64)
from softjax import bending, maps, plots
from softjax.bending import fit as bending_fit

t_start = time.perf_counter()
plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3})

# %% [markdown]
# ## 1. κ(P) for a few fibre angles
#
# `bending.make_params` takes user units (default: ±5° Kevlar, μ̄ = 78 kPa, $\bar\varphi$ = 35°);
# `bending.curvature` solves κ at an array of pressures and returns it in rad/mm and °/mm (it raises
# if a solve fails).

# %%
P = np.linspace(0.0, 80.0, 17)                    # kPa
fig, ax = plt.subplots(figsize=(6.4, 4), layout="constrained")
for a in (5.0, 15.0, 30.0, 45.0):
    params_a = bending.make_params(alpha_deg=(a, -a))
    k = bending.curvature(params_a, P)
    ax.plot(P, np.asarray(k.kappa_deg_per_mm), "o-", ms=3, label=f"±{a:g}°")
ax.set(xlabel="pressure P [kPa]", ylabel="bend per unit length κ [°/mm]",
       title="Bending tube (μ̄ = 78 kPa, Ri = 6.35 mm, Ro = 8.35 mm)")
ax.legend(title="fibre angle")
plt.show()

# %% [markdown]
# Small fibre angles (nearly hoop fibres) prevent radial ballooning but let the tube lengthen freely, so they
# bend the most; steeper fibres also resist the axial stretch of the extensible side. κ grows somewhat
# faster than linearly with P: the neo-Hookean wall softens as its extensible side stretches.
#
# ## 2. A 22 mm segment: bend angle, top and bottom lines
#
# `bending.bend_segment` gives the bend angle and the two line lengths; `bending.pressure_for_bend_kpa` is
# the inverse model (the pressure that reaches a given bend angle).

# %%
params = bending.make_params()                 # ±5°, the finger actuator's bending segments
l0 = 22.0                                      # mm
seg = bending.bend_segment(params, P, l0)
P90 = float(bending.pressure_for_bend_kpa(params, 90.0, l0))
print(f"a {l0:g} mm ±5° segment bends 90° at P = {P90:.2f} kPa")
k90 = bending.curvature(params, P90)
print(f"check with the forward model: κ(P90) × l0 = {float(k90.kappa_deg_per_mm) * l0:.6f}°")
for p_, ang, top, bot in zip(P[::4], seg.angle_deg[::4], seg.top_mm[::4], seg.bottom_mm[::4]):
    print(f"P = {p_:5.1f} kPa: bend {float(ang):6.2f}°, top line {float(top):6.2f} mm, "
          f"bottom line {float(bot):6.2f} mm")

# %%
phi_bar = float(params.phi_bar)
Ri, Ro = float(params.Ri), float(params.Ro)


def draw_segment(ax, kappa, l0, color, label):
    """Side view of a bent segment (mm): the wall section in the bending plane, top side up."""
    s = np.linspace(0.0, l0, 80)

    def line(y0):                      # y0: height of a line above the axis in the reference state
        d = Ri * np.cos(phi_bar) + y0  # lever arm about the neutral axis
        if abs(kappa) < 1e-12:
            return s, np.full_like(s, y0)
        Rn = 1.0 / kappa
        t = kappa * s
        return (Rn + d) * np.sin(t), -Rn - Ri * np.cos(phi_bar) + (Rn + d) * np.cos(t)

    for lo, hi in ((Ri, Ro), (-Ro, -Ri)):
        xa, ya = line(hi)
        xb, yb = line(lo)
        ax.fill(np.r_[xa, xb[::-1]], np.r_[ya, yb[::-1]], color=color, alpha=0.35, lw=0)
    ax.plot(*line(Ri), color=color, lw=1.5, label=label)       # top line (phi = pi)
    ax.plot(*line(-Ri), color=color, lw=1.5, ls="--")          # bottom line (phi = 0)


fig, axs = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
kap = np.asarray(bending.curvature(params, P).kappa_rad_per_mm)
for i, c in zip((0, 4, 8, 12, 16), plt.cm.viridis(np.linspace(0, 0.9, 5))):
    draw_segment(axs[0], kap[i], l0, c, f"{P[i]:g} kPa: {np.degrees(kap[i] * l0):.0f}°")
axs[0].set(aspect="equal", xlabel="x [mm]", ylabel="y [mm]",
           title=f"{l0:g} mm ±5° segment (solid: top line, dashed: bottom line)")
axs[0].legend(fontsize=8, loc="lower left")
axs[1].plot(P, seg.top_mm, "C3o-", ms=3, label="top line (φ = π)")
axs[1].plot(P, seg.bottom_mm, "C0o-", ms=3, label="bottom line (φ = 0)")
axs[1].axhline(l0, color="k", lw=0.8, ls=":")
axs[1].set(xlabel="pressure P [kPa]", ylabel="line length [mm]", title="line lengths and bend angle")
ax2 = axs[1].twinx()
ax2.plot(P, seg.angle_deg, "k--", lw=1.2, label="bend angle ψ")
ax2.set_ylabel("bend angle ψ [°]")
ax2.grid(False)
h1, l1 = axs[1].get_legend_handles_labels()
h2, l2 = ax2.get_legend_handles_labels()
axs[1].legend(h1 + h2, l1 + l2, fontsize=8, loc="upper left")
plt.show()

# %% [markdown]
# The top line lengthens by $R_i(\cos\bar\varphi + 1)\psi$ while the bottom line barely shortens
# ($R_i(1-\cos\bar\varphi)\psi$): the neutral axis lies close to the strain-limited side.
#
# ## 3. κ over fibre angle × pressure
#
# Over the design range of the fibre angle (5°–50°, the bounds of the multi-segment designs). The bending
# model has no limit point (its moment is monotonic in κ), so the whole map is filled; the star is the
# 22 mm segment's 90° design from above.

# %%
t0 = time.perf_counter()
bmap = maps.bending_map(np.linspace(5.0, 50.0, 19), np.linspace(0.0, 100.0, 21), progress=False)
seconds = time.perf_counter() - t0   # the map call's wall time, timed here
print(f"{bmap.meta['states']} states in {seconds:.1f} s (compilation included)")
fig = plots.plot_map(bmap, "kappa", highlight=(5.0, P90, f"±5°, 90° over {l0:g} mm"))
plt.show()

# %% [markdown]
# ## 4. Fitting μ̄ to measured curvatures
#
# The source fitted μ̄ = 78 kPa to one finite-element run. `bending_fit.fit_modulus` fits it to measured
# (P, κ) pairs by Levenberg–Marquardt **through the forward model κ(P)** (gradients by implicit
# differentiation of the root solve): pressure is the controlled variable and κ the noisy measurement, so
# the residual is $\kappa_\mathrm{model}(P_i; \bar\mu) - \kappa_i$.
#
# Here the "measurements" are synthetic: the model with μ̄ = 66 kPa plus 4 % multiplicative noise at 12
# pressures, and the fit starts from the source's 78 kPa.

# %%
rng = np.random.default_rng(7)
P_data = np.linspace(5.0, 60.0, 12)
truth = bending.make_params(mu_kpa=66.0)
kappa_true = np.asarray(bending.curvature(truth, P_data).kappa_rad_per_mm)
kappa_meas = kappa_true * (1.0 + 0.04 * rng.standard_normal(P_data.size))

fit = bending_fit.fit_modulus(P_data, kappa_meas, params=bending.make_params(), mu0_kpa=78.0)
print(f"fitted μ̄ = {fit.mu_kpa:.2f} kPa (truth 66 kPa), rms residual {np.degrees(fit.rms):.4f} °/mm, "
      f"converged = {fit.converged} in {fit.iterations} iterations")

P_fine = np.linspace(0.0, 65.0, 27)
fig, axs = plt.subplots(1, 2, figsize=(11, 3.8), layout="constrained", gridspec_kw={"width_ratios": [2, 1]})
axs[0].plot(P_data, np.degrees(kappa_meas), "ko", label="measured (synthetic)")
axs[0].plot(P_fine, bending.curvature(bending.make_params(), P_fine).kappa_deg_per_mm, "C7--",
            label="start: μ̄ = 78 kPa")
axs[0].plot(P_fine, bending.curvature(fit.params, P_fine).kappa_deg_per_mm, "C3-",
            label=f"fit: μ̄ = {fit.mu_kpa:.1f} kPa")
axs[0].set(xlabel="pressure P [kPa]", ylabel="κ [°/mm]", title="fit of the effective modulus (±5°)")
axs[0].legend()
axs[1].axhline(0, color="k", lw=0.8)
axs[1].plot(P_data, np.degrees(fit.residuals), "C3o")
axs[1].set(xlabel="pressure P [kPa]", ylabel="κ model − measured [°/mm]", title="residuals")
plt.show()

# %% [markdown]
# **μ̄ and φ̄ together.** From one fibre angle μ̄ and $\bar\varphi$ are hard to separate (both mainly set the
# slope of κ(P)); with data at two fibre angles (`alpha_deg` per point) both can be fitted. Here the data
# come from μ̄ = 66 kPa, φ̄ = 40° with 1 % noise at ±5° and ±30°: μ̄ is recovered closely, φ̄ only to a few
# degrees — it is the weakly determined parameter, worth knowing before trusting a fitted φ̄.

# %%
truth2 = bending.make_params(mu_kpa=66.0, phi_bar_deg=40.0)
alpha_pts = np.r_[np.full(8, 5.0), np.full(8, 30.0)]
P2 = np.r_[np.linspace(5, 60, 8), np.linspace(5, 60, 8)]
truth2_30 = bending.make_params(alpha_deg=(30.0, -30.0), mu_kpa=66.0, phi_bar_deg=40.0)
k2 = np.r_[np.asarray(bending.curvature(truth2, P2[:8]).kappa_rad_per_mm),
           np.asarray(bending.curvature(truth2_30, P2[8:]).kappa_rad_per_mm)]
k2 = k2 * (1.0 + 0.01 * rng.standard_normal(k2.size))
fit2 = bending_fit.fit_modulus(P2, k2, alpha_deg=alpha_pts, fit_phi_bar=True)
print(f"fitted μ̄ = {fit2.mu_kpa:.2f} kPa (truth 66), φ̄ = {fit2.phi_bar_deg:.2f}° (truth 40), "
      f"converged = {fit2.converged} in {fit2.iterations} iterations")

# %%
print(f"notebook run time (this kernel): {time.perf_counter() - t_start:.0f} s")
