# %% [markdown]
# # 1 · The fibre-reinforced tube: extend, expand, twist
#
# A soft elastomer tube, closed at both ends and wrapped in inextensible fibres, is the basic
# pneumatic muscle: depending on the **fibre angle** it extends, contracts, expands or twists when
# pressurised. This notebook solves its equilibrium (free and blocked), follows a pressure ramp up to a
# **limit point**, maps stretch and twist over fibre angle × pressure, and chooses a fibre angle for a
# target extension or twist with Newton's method on `jax.grad` **through the equilibrium solve**.
#
# **Units.** Lengths in mm, pressures in kPa, angles in degrees at every public function;
# **the fibre angle α is measured from the hoop (circumferential) direction**: α = 0° is a hoop fibre,
# α = 90° an axial one. Importing `softjax` switches JAX to float64.
#
# ## The model (docs/physics.md §2, Connolly 2018, A.4.2)
#
# Reference tube: inner radius $R_i = 6.35$ mm, elastomer wall $R_m - R_i = 2$ mm (Dragon Skin 10,
# neo-Hookean, $\mu = 85$ kPa), a thin effective fibre layer $R_m\ldots R_o$ holding Kevlar fibres
# ($E = 31\,067$ MPa) at angles $\pm\alpha$ (or a single family at $+\alpha$). The deformation is an
# extension $\lambda_z$, an inflation and a twist $\tau$ (rad per deformed mm):
#
# $$ r^2 = r_i^2 + \frac{R^2 - R_i^2}{\lambda_z}, \qquad \theta = \Theta + \tau z, \qquad z = \lambda_z Z,
# \qquad
# \mathbf F = \begin{pmatrix} \frac{R}{r\lambda_z} & 0 & 0 \\ 0 & \frac{r}{R} & r\tau\lambda_z \\
# 0 & 0 & \lambda_z \end{pmatrix}. $$
#
# Energies: $W = \frac{\mu}{2}(I_1 - 3)$ in the elastomer and, in the fibre layer, a mixture
# $W = c_1\frac{\mu}{2}(I_1-3) + \sum_k c_{2k}\,\frac{E}{2}(\sqrt{I_{4k}}-1)^2$
# with $I_{4k} = |\mathbf F\mathbf S_k|^2$
# and $\mathbf S_k = (0, \cos\alpha_k, \sin\alpha_k)$. Stresses come from `jax.grad` of the energies.
# The three unknowns $(\lambda_z, r_i, \tau)$ solve
#
# $$ R_1 = \int_{r_i}^{r_o} \frac{\sigma'_{\theta\theta} - \sigma'_{rr}}{r}\,dr - P = 0, \quad
#    R_2 = \pi\int_{r_i}^{r_o} (2\sigma'_{zz} - \sigma'_{rr} - \sigma'_{\theta\theta})\, r\,dr = 0, \quad
#    R_3 = 2\pi\int_{r_i}^{r_o} \sigma'_{\theta z}\, r^2\,dr = 0 $$
#
# (radial equilibrium, axial load of the closed ends, end torque). **Blocked** states fix
# $\lambda_z$ (the constraint then carries the axial force $R_2$) or $\tau$ (it carries the torque $R_3$).

# %%
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import softjax  # noqa: F401  (enables float64)
from softjax import LimitPointError, maps, plots, tube
from softjax.core.errors import InadmissibleError, UnstableError
from softjax.core import units
from softjax.core.solver import SolverOptions

t_start = time.perf_counter()
plt.rcParams.update({"figure.dpi": 110, "axes.grid": True, "grid.alpha": 0.3})

# %% [markdown]
# ## 1. States: free, blocked extension, blocked twist
#
# `tube.make_params` builds the tube from user units (thesis defaults: Dragon Skin 10, Kevlar, 13 fibres
# per family per unit $\sin|\alpha|$); `tube.state` returns the equilibrium at a pressure in user units,
# or raises if there is none. A symmetric ±40° tube lies just above the *magic angle* (≈ 35° from the
# hoop): it **contracts** and expands.

# %%
sym = tube.make_params(alpha_deg=(40.0, -40.0))          # Dragon Skin 10, Ri = 6.35 mm, wall 2 mm
free = tube.state(sym, 40.0)                              # free tube at 40 kPa
print(f"free ±40° tube at 40 kPa: λz = {free.lambda_z:.4f}, ri = {free.ri_mm:.3f} mm, "
      f"ro/Ro = {free.ro_over_Ro:.4f}, τ = {free.tau_deg_per_mm:.1e} °/mm "
      f"(converged = {free.converged}, residual {free.residual_norm:.1e})")
held = tube.state(sym, 40.0, opts=tube.Options(mode="blocked_extension"), constraint=1.0)
print(f"ends held at λz = 1:        axial force carried = {held.force_n:+.3f} N (tension +), "
      f"ri = {held.ri_mm:.3f} mm")

# %% [markdown]
# A **single family** at +40° twists (τ < 0 in this frame; −40° would twist the other way). Holding its
# ends against rotation gives the blocking torque:

# %%
single = tube.make_params(alpha_deg=(40.0,))
s15 = tube.state(single, 15.0)
print(f"single +40° family at 15 kPa: λz = {s15.lambda_z:.4f}, τ = {s15.tau_deg_per_mm:.3f} °/mm, "
      f"ri = {s15.ri_mm:.3f} mm")
b = tube.state(single, 15.0, opts=tube.Options(mode="blocked_twist"), constraint=0.0)
print(f"twist blocked (τ = 0):         torque carried = {b.torque_n_mm:.2f} N·mm, λz = {b.lambda_z:.4f}")
print(f"this tube's limit pressure:    {s15.limit_kpa:.2f} kPa")

# %% [markdown]
# ## 2. A pressure ramp and its limit point
#
# A soft single-family tube cannot be pressurised indefinitely: as it twists, its fibres unwind
# towards the axis, the hoop reinforcement disappears and the tube balloons. The pressure reaches a
# **maximum** $P_\max$ on the loaded branch, and above it there is no equilibrium. The engine finds it
# by continuation in the inner radius (a displacement-like control) and bisection on $dP/dr_i = 0$,
# and reports it — it never returns a state from the far branch.
#
# `tube.ramp` follows an ascending list of pressures (MPa inside the engine,
# converted with `units.kpa_to_mpa`) with warm starts and returns the batched states and the limit
# point; states past the limit are flagged `ok = False`. Near a fold the branch is a
# parabola, $r_i - r_i^\ast \propto \sqrt{P_\max - P}$, so we space the pressures as
# $P = P_\max\,(1 - (1-s)^2)$ with uniform $s$ (the limit pressure comes from `tube.state` above),
# and we allow the damped Newton solver more steps (`SolverOptions(max_iter=300)`), which it needs
# close to the fold.

# %%
s_ramp = np.linspace(0.0, 0.99, 30)
P_kpa = np.r_[s15.limit_kpa * (1.0 - (1.0 - s_ramp) ** 2), 32.0, 34.0, 36.0]
opts = SolverOptions(max_iter=300, max_halvings=20)
ramp = jax.jit(tube.ramp, static_argnames="opts")
states, lp = ramp(single, units.kpa_to_mpa(jnp.asarray(P_kpa)), opts=tube.Options(solver=opts))
ok = np.asarray(states.ok)
P_lim = float(units.mpa_to_kpa(lp.load))
lam_lim, ri_lim, tau_lim, _ = np.asarray(lp.y)
print(f"limit point found: {bool(lp.found)} at P_max = {P_lim:.2f} kPa "
      f"(λz = {lam_lim:.3f}, ri = {ri_lim:.2f} mm, τ = {np.degrees(tau_lim):.2f} °/mm)")
print(f"{ok.sum()} of {ok.size} ramp pressures lie on the loaded branch "
      f"(the last at {P_kpa[ok][-1]:.2f} kPa, ri = {float(states.ri[ok][-1]):.2f} mm)")

try:
    tube.state(single, 35.0)
except (LimitPointError, InadmissibleError, UnstableError) as err:
    print(f"tube.state(single, 35 kPa) raises {type(err).__name__}:", err)

# %%
Ro = sym.Ri + sym.wall + sym.fibre_layer
masked = lambda x: np.where(ok, np.asarray(x), np.nan)
fig, axs = plt.subplots(1, 3, figsize=(11, 3.4), layout="constrained")
series = [(masked(states.lambda_z), lam_lim, r"axial stretch $\lambda_z$ [-]"),
          (masked(units.rad_to_deg(states.tau)), np.degrees(tau_lim), r"twist $\tau$ [°/mm]"),
          (masked(states.ri), ri_lim, r"inner radius $r_i$ [mm]")]
for ax, (y, y_lim, label) in zip(axs, series):
    ax.plot(P_kpa, y, "o-", ms=3, label="loaded branch")
    ax.plot([P_lim], [y_lim], "*", ms=14, mfc="gold", mec="k", label=f"limit point {P_lim:.1f} kPa")
    ax.axvspan(P_lim, P_kpa[-1], color="0.85", hatch="///", ec="0.6", label="no equilibrium")
    ax.set(xlabel="pressure P [kPa]", ylabel=label, xlim=(0, P_kpa[-1]))
axs[0].legend(fontsize=8, loc="upper left")
fig.suptitle("Single-family (+40°) Dragon Skin 10 tube: pressure ramp up to its limit point")
plt.show()

# %% [markdown]
# Near the limit the curves steepen ($dr_i/dP \to \infty$): the inner radius runs away from 6.35 mm to
# three times that at the pressure maximum, the tube lengthens by a third and twists by 4 °/mm. The
# stars are the state at $P_\max$ (from the continuation in $r_i$); the last ≈ 0.2 kPa below it are
# not resolved by the pressure-controlled ramp (its Newton solve stops converging there).
#
# ## 3. Design maps: λz and τ over fibre angle × pressure
#
# `softjax.maps` sweeps one parameter against pressure (a warm-started ramp per angle, vmapped and
# chunked), masks every cell without a state and overlays the limit curve; `softjax.plots.plot_map`
# draws it: only cells whose state is `ok` are coloured (the colour bar spans those cells only); every
# other cell is drawn as its own hatched grey category, named in the legend with its count; the
# caption box lists the parameters (elastomer, geometry, fibres, grid). A small 25 × 21 grid keeps this
# notebook fast (the defaults are 81 × 81).

# %%
alphas = np.linspace(5.0, 80.0, 25)
pressures = np.linspace(0.0, 60.0, 21)
t0 = time.perf_counter()
ext = maps.extension_map(alphas, pressures, progress=False)   # symmetric ±α tube
seconds = time.perf_counter() - t0   # the map call's wall time, timed here
print(f"{ext.meta['states']} states in {seconds:.1f} s (compilation included)")
fig = plots.plot_map(ext, "lambda_z", highlight=(40.0, 40.0, "±40° at 40 kPa"))
plt.show()

# %% [markdown]
# Below the magic angle (≈ 35°, the λz = 1 contour, white in the diverging colour map) the symmetric
# tube **extends** (orange), above it it **contracts** (purple); it never twists (τ = 0 by symmetry) and
# has no limit point below 60 kPa. The grey cross-hatched cells at α ≥ 77° above ≈ 33 kPa are
# **inadmissible**: there the near-axial tube swells past ri = 4 Ri, the end of the range the limit
# search covers, so no trustworthy state is reported. They are drawn as their own category (legend:
# 17 cells), outside the colour scale, and no contour line crosses them.

# %%
t0 = time.perf_counter()
tw = maps.twist_map(alphas, pressures, progress=False)        # single family at +α
seconds = time.perf_counter() - t0   # the map call's wall time, timed here
print(f"{tw.meta['states']} states in {seconds:.1f} s (compilation included)")
fig = plots.plot_map(tw, "tau")
plt.show()

# %% [markdown]
# A single family twists (more strongly as pressure rises), and every angle has a limit pressure
# (dashed curve): the white, ///-hatched cells above it have no equilibrium on the loaded branch
# (legend: past the limit point, with the number of cells). Steep fibres (large α)
# give little hoop support and balloon early, near 23 kPa.
#
# ## 4. Choosing a fibre angle with a gradient step
#
# Because `tube.solve` is differentiable (implicit differentiation of the Newton solve), the
# sensitivity $d\lambda_z/d\alpha$ at a fixed pressure is one `jax.grad` call. Newton's method on
# $g(\alpha) = \lambda_z(\alpha, P) - \lambda_z^\star$,
#
# $$ \alpha_{n+1} = \alpha_n - \frac{\lambda_z(\alpha_n) - \lambda_z^\star}{d\lambda_z/d\alpha(\alpha_n)}, $$
#
# finds the ±α tube that extends to $\lambda_z^\star = 1.2$ at 40 kPa. `tube.solve` works in internal
# units (MPa, rad) and returns flags instead of raising; we check them at every step.

# %%
P_design = units.kpa_to_mpa(40.0)
target_lambda = 1.2


def stretch_of_angle(alpha_deg):
    a = units.deg_to_rad(alpha_deg)
    st = tube.solve(sym._replace(alpha=jnp.stack([a, -a])), P_design)
    return st.lambda_z, st


stretch_and_slope = jax.jit(jax.value_and_grad(stretch_of_angle, has_aux=True))

alpha = 30.0
for it in range(6):
    (lam, st), dlam = stretch_and_slope(alpha)
    print(f"step {it}: α = {alpha:8.4f}°  λz = {float(lam):.10f}  dλz/dα = {float(dlam):+.5f} /°  "
          f"converged = {bool(st.converged)}")
    if abs(float(lam) - target_lambda) < 1e-12:
        break
    alpha = alpha - (float(lam) - target_lambda) / float(dlam)
alpha_ext = alpha

check = tube.state(tube.make_params((alpha_ext, -alpha_ext)), 40.0)   # independent eager check
print(f"\n±{alpha_ext:.3f}° tube at 40 kPa: λz = {check.lambda_z:.6f} (target {target_lambda}), "
      f"limit pressure {check.limit_kpa:.0f} kPa")

# %% [markdown]
# The same step for **twist**: a single family giving $\tau^\star = -1$ °/mm at 15 kPa. At a fixed
# pressure the twist is largest in magnitude near α ≈ 30°, so a target twist has two angles; Newton
# started at 50° finds the steeper one (the step is clipped to the 5°–80° range as a safeguard). Here
# the limit matters, so the result is checked with `tube.state`, which would raise past the limit.

# %%
P_twist, target_tau = units.kpa_to_mpa(15.0), -1.0


def twist_of_angle(alpha_deg):
    st = tube.solve(single._replace(alpha=jnp.atleast_1d(units.deg_to_rad(alpha_deg))), P_twist)
    return units.rad_to_deg(st.tau), st


twist_and_slope = jax.jit(jax.value_and_grad(twist_of_angle, has_aux=True))
alpha = 50.0
for it in range(8):
    (tau, st), dtau = twist_and_slope(alpha)
    print(f"step {it}: α = {alpha:8.4f}°  τ = {float(tau):+.10f} °/mm  dτ/dα = {float(dtau):+.5f}  "
          f"converged = {bool(st.converged)}")
    if abs(float(tau) - target_tau) < 1e-10:
        break
    alpha = float(np.clip(alpha - (float(tau) - target_tau) / float(dtau), 5.0, 80.0))
alpha_tw = alpha
check = tube.state(tube.make_params((alpha_tw,)), 15.0)
print(f"\nsingle {alpha_tw:.3f}° family at 15 kPa: τ = {check.tau_deg_per_mm:.6f} °/mm, "
      f"limit pressure {check.limit_kpa:.1f} kPa")

# %%
fig, ax = plt.subplots(1, 2, figsize=(11, 5.4), layout="constrained")
plots.plot_map(ext, "lambda_z", ax=ax[0], contours=[target_lambda],
               highlight=(alpha_ext, 40.0, f"±{alpha_ext:.1f}°: λz = 1.2 at 40 kPa"))
plots.plot_map(tw, "tau", ax=ax[1], contours=[target_tau],
               highlight=(alpha_tw, 15.0, f"{alpha_tw:.1f}°: τ = −1 °/mm at 15 kPa"))
plt.show()

# %% [markdown]
# Each star sits on its target contour: the gradient step lands on the design the map shows,
# without computing the map.
#
# ## 5. Interactive: fibre angle and pressure → the deformed tube
#
# A side view of a 60 mm long ±α tube: outer surface and the fibres on its front half, drawn from the
# kinematics above (a fibre starting at $\Theta_0$ follows $\Theta = \Theta_0 + Z\cot\alpha/R_o$,
# then $\theta = \Theta + \tau z$, $z = \lambda_z Z$, $r = r_o$). With `ipywidgets` installed (not a
# softjax dependency) the cell shows sliders; otherwise — or headless, `SOFTJAX_STATIC=1` — a grid
# of static panels.

# %%
import os

L0 = 60.0   # reference length, mm


def draw_tube(ax, alpha_deg, p_kpa, single_family=False):
    """Side view of the deformed tube (mm) at p_kpa, fibres at ±alpha_deg (or +alpha_deg only)."""
    fams = (alpha_deg,) if single_family else (alpha_deg, -alpha_deg)
    params = tube.make_params(fams)
    try:
        st = tube.state(params, p_kpa)
    except (LimitPointError, InadmissibleError, UnstableError) as err:
        ax.text(0.5, 0.5, f"no equilibrium\n(P_max = {err.limit:.1f} kPa)", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_title(f"α = ±{alpha_deg:g}°, P = {p_kpa:g} kPa", fontsize=9)
        return
    Ro_ = params.Ri + params.wall + params.fibre_layer
    ax.add_patch(plt.Rectangle((0, -Ro_), L0, 2 * Ro_, fill=False, ls="--", ec="0.6", lw=0.8))
    length = st.lambda_z * L0
    ax.add_patch(plt.Rectangle((0, -st.ro_mm), length, 2 * st.ro_mm, fc="#f6d7b0", ec="k", lw=1.0))
    Z = np.linspace(0.0, L0, 600)
    n_fib = max(int(round(13 * np.sin(np.radians(abs(alpha_deg))))), 1)
    for a, color in zip(fams, ("C0", "C3")):
        for th0 in 2 * np.pi * np.arange(n_fib) / n_fib:
            theta = th0 + Z / np.tan(np.radians(a)) / Ro_ + st.tau_rad_per_mm * st.lambda_z * Z
            y = st.ro_mm * np.sin(theta)
            y[np.cos(theta) < 0] = np.nan          # back half hidden
            ax.plot(st.lambda_z * Z, y, color=color, lw=0.7)
    ax.set(xlim=(-2, 1.6 * L0), ylim=(-16, 16), aspect="equal")
    ax.set_title(f"α = ±{alpha_deg:g}°, P = {p_kpa:g} kPa: λz = {st.lambda_z:.3f}, "
                 f"ro/Ro = {st.ro_over_Ro:.3f}", fontsize=9)
    ax.set_xlabel("z [mm]")
    ax.set_ylabel("[mm]")


try:
    if os.environ.get("SOFTJAX_STATIC"):
        raise ImportError("static mode requested")
    import ipywidgets as widgets

    def _show(alpha_deg=20.0, p_kpa=40.0):
        fig, ax = plt.subplots(figsize=(8, 3), layout="constrained")
        draw_tube(ax, alpha_deg, p_kpa)
        plt.show()

    widgets.interact(_show, alpha_deg=widgets.FloatSlider(value=20, min=5, max=80, step=1,
                                                          description="α [°]"),
                     p_kpa=widgets.FloatSlider(value=40, min=0, max=80, step=2, description="P [kPa]"))
except ImportError:
    fig, axs = plt.subplots(3, 2, figsize=(11, 6.8), layout="constrained")
    for row, a in zip(axs, (15.0, 35.3, 60.0)):
        for ax, p in zip(row, (0.0, 60.0)):
            draw_tube(ax, a, p)
    fig.suptitle("±α Dragon Skin 10 tubes, 60 mm long (dashed: undeformed outline)")
    plt.show()

# %% [markdown]
# At 15° the tube lengthens, at the magic angle (35.3°) it keeps its length and only inflates, at 60°
# it shortens and widens — a McKibben-like contractor.

# %%
print(f"notebook run time (this kernel): {time.perf_counter() - t_start:.0f} s")
