# %% [markdown]
# # 4 · Designing the index-finger and thumb actuators
#
# A soft robotic finger is one elastomer tube made of **segments** — extending, twisting and bending —
# fed by a single pressure. Choosing each segment's fibre angle and length so that the actuator follows a
# finger's motion is the design problem of Connolly's chapter 4.3. softjax solves it with **gradients
# through the equilibrium solves** (implicit differentiation of the tube and bending models) instead of the
# source's finite differences. This notebook designs both published actuators from their design files
# `designs/index_finger.toml` and `designs/thumb.toml` and plots the 3-D configurations.
#
# **Units:** mm, kPa, degrees (fibre angle from the hoop direction).
#
# ## The problem (docs/physics.md §5, Connolly 2018, ch. 4.3 / A.5)
#
# Each segment $i$ at pressure $P$ responds by the tube model of notebook 1 (extending: $\lambda_z$;
# twisting: a single family, end rotation $\tau\lambda_z l_{0,i}$) or the bending model of notebook 2
# (bend $\psi_i = \kappa(P)\, l_{0,i}$). The line that follows the motion (the top line, finger on top) has
# length $\lambda_z l_0$ in a tube segment and $l_0 + R_i\psi(\cos\bar\varphi + 1)$ in a bending segment. A
# **link** spans half of each bending segment at its ends plus the extending segments between; the joints
# sit at the middles of the bending segments. Targets are $N = 4$ configurations, each a set of link
# lengths $L_{cj}$, bend angles $\psi_{cj}$ (and, for the thumb, twist angles). Variables: every fibre
# angle, the lengths of bending and twisting segments (extending lengths follow from the link lengths) and
# the pressure of each configuration $P_c$, within the source's bounds
# $5° \le \alpha \le 50°$, $10 \le l_\text{bend} \le 30$ mm, $0 \le P \le 80$ kPa. The objective (file key
# `objective.kind = "links"`) is the weighted least-squares misfit
#
# $$ f = \sum_c \Bigl[ \sum_j w_L^2 (L_{cj}^\text{model} - L_{cj})^2 + \sum_j w_\psi^2 (\psi_{cj}^\text{model}
#   - \psi_{cj})^2 + \sum_j w_\theta^2 (\theta_{cj}^\text{model} - \theta_{cj})^2 \Bigr], $$
#
# solved by a bounded Levenberg–Marquardt whose Jacobian comes from `jax.jacfwd` through the solves,
# started from the source's initial guess (every α = 5°, every bending length 10 mm, pressures equally
# spaced in (0, 80] kPa).
#
# The recorded finger trajectories of the source are not public: the design files' targets were generated
# by softjax's forward model from the **published designs**, so a successful design recovers them.

# %%
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import softjax  # noqa: F401  (enables float64)
from softjax.actuator import designfile, targets
from softjax.actuator.run import design as run_design
from softjax.actuator.segments import ElastomerModels
from softjax.plots import recipe as recipe_plots
from softjax.reports import recipe as recipe_report

t_start = time.perf_counter()
plt.rcParams.update({"figure.dpi": 110})
DESIGNS = next(p for p in (Path("designs"), Path("../designs")) if p.is_dir())

# %% [markdown]
# ## 1. The index finger: the design file

# %%
index = designfile.load(DESIGNS / "index_finger.toml")
print(f"{index.name}: {index.description}\n")
for s in index.actuator.segments:
    print(f"  {s.name:5s} {s.kind:10s} published: ±{s.published_alpha_deg:g}°, {s.published_length_mm:g} mm")
t = index.targets["default"]
print(f"\ntargets ({t.n} configurations): link lengths [mm] / bend angles [°]")
for L, B in zip(t.links_mm, t.bends_deg):
    print("  " + "  ".join(f"{x:6.2f}" for x in L) + "   |  " + "  ".join(f"{x:6.2f}" for x in B))

# %% [markdown]
# ## 2. Design it
#
# `softjax.actuator.run.design` is what `softjax design designs/index_finger.toml` runs: it builds the
# problem from the file, runs the optimiser and evaluates the best design. The file asks for 4 starts and
# up to 100 iterations; to keep this notebook fast (it runs in CI) we use **one start** (the source's
# guess) and **30 iterations**, which already recovers the published design here. Run the CLI for the full
# search.

# %%
models = ElastomerModels(index.actuator.materials)
t0 = time.perf_counter()
pb, ev, sim, res = run_design(index, models, starts=1, max_iter=30, verbose=None)
print(f"designed in {time.perf_counter() - t0:.1f} s (compilation included); objective "
      f"{float(res.value[res.best]):.3e}")
rec = recipe_report.build(pb, index, ev, sim, res, "default", softjax.__version__, 0.0)


def print_recipe(rec):
    print(f"{'segment':8s} {'type':10s} {'l0 [mm]':>8s} {'α [°]':>7s}   published")
    for s in rec["segments"]:
        pub = s["published"]
        print(f"{s['name']:8s} {s['type']:10s} {s['initial_length_mm']:8.2f} "
              f"{s['fibre_angles_deg'][0]:7.2f}   "
              + (f"{pub['length_mm']:6.2f} mm, {pub['alpha_deg']:5.2f}°" if pub else "-"))
    print("pressures [kPa]: " + ", ".join(f"{c['pressure_kpa']:.2f}" for c in rec["configurations"]))
    print("max |error|: " + ", ".join(f"{k} {v:.3g}" for k, v in rec["max_abs_error"].items()))


print_recipe(rec)

# %% [markdown]
# ## 3. The configurations
#
# `recipe_plots.figures` draws what `softjax design` writes (`configurations_2d.png`, `configurations_3d.png`,
# `errors.png`). Since the targets were generated from the published design, the exact target shape is
# that design's line at the target pressures (`targets.simulate`), passed as `reference`: it is drawn as
# a broad pale band with its joints as open circles, and the designed line as a thin line of the same
# colour on top, with its joints as dots. A design that meets its targets lies inside the bands with its
# dots inside the circles; a miss leaves the band. (Without `reference`, as in the CLI, the target is
# drawn from its link lengths along the line, bend and twist angles; for this design the two coincide.)


# %%
def plot_configurations(design_file, models, pb, sim, which="configurations_2d.png"):
    alpha_pub, len_pub = targets.published(design_file.actuator)
    ref = targets.simulate(models, design_file.actuator, alpha_pub, len_pub, pb.targets.pressures_kpa)
    figs = dict(recipe_plots.figures(pb, sim, reference=ref, title=design_file.name))
    for name, f in figs.items():
        if name != which:
            plt.close(f)
    return figs[which]


fig = plot_configurations(index, models, pb, sim)
plt.show()

# %% [markdown]
# The actuator starts along +x and curls towards −z (the finger closes). The index actuator has no
# twisting segment, so all motion is in the x–z plane and the figure shows one side view. At every
# pressure the designed line lies inside the target band and its joints (dots) sit in the target joints
# (circles) of MCP, PIP and DIP: the optimiser has recovered the published design (table above) from the
# source's initial guess.
#
# ## 4. The thumb: a twist turns the bending plane
#
# The thumb actuator starts with a **twisting** segment (one fibre family at 5°) that rotates the bending
# plane as pressure rises, so the thumb tip moves out of plane (opposition). Its links are measured from the
# middle of the first bending segment (`first_link = "first_joint"`), and its targets include twist angles.
# One start, 40 iterations here (the file asks for more).

# %%
thumb = designfile.load(DESIGNS / "thumb.toml")
models_t = ElastomerModels(thumb.actuator.materials)
t0 = time.perf_counter()
pb_t, ev_t, sim_t, res_t = run_design(thumb, models_t, starts=1, max_iter=40, verbose=None)
print(f"designed in {time.perf_counter() - t0:.1f} s (compilation included); objective "
      f"{float(res_t.value[res_t.best]):.3e}")
rec_t = recipe_report.build(pb_t, thumb, ev_t, sim_t, res_t, "default", softjax.__version__, 0.0)
print_recipe(rec_t)

# %%
fig = plot_configurations(thumb, models_t, pb_t, sim_t)
plt.show()
fig = plot_configurations(thumb, models_t, pb_t, sim_t, "configurations_3d.png")
plt.show()

# %% [markdown]
# The twisting segment at the base turns the whole chain about x as pressure rises, so the later bends
# leave the x–z plane: the figure has a side view and a top view (x–y), and the 3-D view shows the
# twisted bending planes — the out-of-plane motion a thumb needs to oppose the fingers. The joints are
# named after the design file's bending segments (CMC, MCP, IP). After
# one start and 40 iterations the optimiser has not fully converged (objective ≈ 3e-3 against 1e-4 for
# the index): the twisting segment is still ≈ 1 mm short of the published 25 mm, although every link,
# bend and twist already matches its target to better than 0.03 mm / 0.03°. The full run of the CLI
# (`softjax design designs/thumb.toml`) goes further.
#
# ## 5. How good is the design?
#
# Errors per configuration (model − target) of both designs, and a forward check: `targets.simulate` runs
# the **published** design at the designed pressures; the two agree to the optimiser's tolerance.

# %%
fig, axs = plt.subplots(1, 3, figsize=(12, 3.4), layout="constrained")
for ax, (s, p, name) in zip(axs[:2], ((sim, pb, "index"), (sim_t, pb_t, "thumb"))):
    eL = np.abs(s.links_mm - np.asarray(p.targets.links_mm)).max(axis=1)
    eB = np.abs(s.bends_deg - np.asarray(p.targets.bends_deg)).max(axis=1)
    x = np.arange(p.targets.n)
    ax.bar(x - 0.2, eL, 0.4, color="C0", label="max |link error| (mm, left axis)")
    ax2 = ax.twinx()  # angles on their own axis: a length and an angle share no unit
    ax2.bar(x + 0.2, eB, 0.4, color="C1", label="max |bend error| (°, right axis)")
    if p.targets.twists_deg is not None:
        eT = np.abs(s.twists_deg - np.asarray(p.targets.twists_deg)).max(axis=1)
        ax2.plot(x, eT, "k^", label="max |twist error| (°, right axis)")
    ax.set_xticks(x, [f"{q:g} kPa" for q in s.pressures_kpa])
    ax.set(title=f"{name}: error per configuration", ylabel="link length error (mm)")
    ax2.set_ylabel("angle error (°)")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7)
    ax.grid(axis="y", alpha=0.3)

alpha_pub, len_pub = targets.published(index.actuator)
check = targets.simulate(models, index.actuator, alpha_pub, len_pub, sim.pressures_kpa)
axs[2].plot(sim.pressures_kpa, sim.bends_deg, "o-",
            label=["MCP (designed)", "PIP (designed)", "DIP (designed)"])
axs[2].set_prop_cycle(None)
axs[2].plot(sim.pressures_kpa, check.bends_deg, "x--", ms=8)
axs[2].set(xlabel="pressure P [kPa]", ylabel="bend angle [°]",
           title="index: designed (o) vs published (x) design")
axs[2].legend(fontsize=7)
axs[2].grid(alpha=0.3)
plt.show()

# %%
print(f"notebook run time (this kernel): {time.perf_counter() - t_start:.0f} s")
