"""Fabrication tolerances: how far a built actuator's motion scatters, and designs that scatter less.

docs/physics.md section 5.8. A wound actuator never matches its recipe: fibre angles are laid by hand,
segment lengths are cut and wound with an error, the fibre windings between segments take up length,
and elastomer moduli vary from batch to batch. :class:`Tolerances` (the design file's ``[tolerances]``
table) describes these as independent random perturbations of a design, in user units:

* ``alpha[SEG]``: the fibre angle of every segment, deg (both families of a segment move together);
* ``length[SEG]``: the initial length of every segment, mm;
* ``winding[A|B]``: the length taken up by the fibre winding between consecutive segments A and B,
  mm. It is a short passive ring: it takes half its width from the active length of each neighbour
  and adds its full width, unstretched, unbent and untwisted, to the link it lies in (mean
  ``winding_mean_mm``: the recipe's boundaries carry no winding, so a mean offset is a bias);
* ``elastomer_mu``: the relative change of the wall modulus of every tube (extending, twisting,
  expanding) segment (one batch per actuator), fraction;
* ``bending_mu``: the relative change of the effective modulus of every bending segment, fraction.

Each is Gaussian (``*_sd_*`` keys: a standard deviation) or uniform (``*_bound_*`` keys: ± a half
width, standard deviation half width / sqrt(3)). The perturbation vector delta (d,) stacks them in
that order (:func:`components`). :func:`measures_of` maps delta to every link length (mm), bend and
twist angle (deg) at every configuration at the design's pressures, with the ``ok`` flags, through the
same forward chain as the design (responses with traced modulus factors,
:func:`softjax.actuator.segments.responses`), so:

* linearised propagation (:func:`linearised`): J = d(measures)/d(delta) by forward-mode
  differentiation at the mean of delta (exact implicit derivatives of the equilibrium solves),
  covariance J diag(sd^2) J^T per configuration;
* Monte Carlo (:func:`monte_carlo`): one jitted, vmapped call over S (>= 1000) samples; a sample is
  *feasible* when every state at every configuration is ``ok`` (converged, stable, admissible, below
  the limit pressure); infeasible samples are counted and left out of every spread statistic;
* the sensitivity table (:func:`sensitivity`): for every output, the contribution |J_ij| sd_j of each
  tolerance in user units, ranked;
* robust design (:class:`RobustProblem`): the residuals of K common-random-number samples divided by
  sqrt(K), so the unchanged least-squares optimiser minimises the sample-average squared error; or
  (``robust_mode = "stochastic"``) Adam on fresh samples every step (:mod:`.stochastic`).

Modules, one concept each:

* :mod:`.spec`: the specification: :class:`Tolerances` (read from the design file's ``[tolerances]``
  by :mod:`softjax.actuator.designfile`), the perturbation vector's :func:`components` and
  :func:`sample`, and :func:`design_of_recipe` (the design a recipe.json describes);
* :mod:`.propagation`: the perturbed design's measures (:func:`measures_of`), the linearised and Monte
  Carlo propagations as compiled JAX programs, their spread statistics and the sensitivity table,
  typed NumPy results without timings;
* :mod:`.analysis`: :func:`analyse`, both propagations of one design, timed by it as their caller
  (:class:`Timing`);
* :mod:`.robust`: the robust least-squares problem (:class:`RobustProblem`), :func:`robust_design`
  and the two designs under the same fresh samples (:func:`comparison`);
* :mod:`.stochastic`: the ``"stochastic"`` robust design, Adam on fresh samples (the only module that
  imports optax; not imported by this package until that mode runs): a numerical result without
  timings, and its driver ``timed_design`` returning the seconds alongside (``stochastic.Timing``);

The JSON blocks and English sentences built from these typed results are
:mod:`softjax.reports.tolerance` (``report``, ``compare``, ``sentence``, ``summary_line``); the
figures' scatter of the Monte Carlo samples is :mod:`softjax.plots.tolerance` (``sample_chains``).
"""

from softjax.actuator.tolerance.analysis import Analysis, Timing, analyse
from softjax.actuator.tolerance.propagation import (
    Contribution,
    Linearised,
    MonteCarlo,
    Perturbed,
    SensitivityRow,
    Spread,
    boundary_matrix,
    flat_outputs,
    linearised,
    linearised_map,
    linearised_program,
    measures_of,
    monte_carlo,
    monte_carlo_map,
    monte_carlo_program,
    output_names,
    perturbed,
    perturbed_table,
    sensitivity,
    spread,
)
from softjax.actuator.tolerance.robust import (
    ROBUST_FTOL,
    Comparison,
    RobustProblem,
    comparison,
    robust_design,
)
from softjax.actuator.tolerance.spec import (
    DISTRIBUTIONS,
    QUANTITIES,
    ROBUST_MODES,
    ROBUST_SCHEDULES,
    Components,
    Tolerances,
    components,
    design_of_recipe,
    sample,
)

__all__ = [
    # spec
    "DISTRIBUTIONS",
    "QUANTITIES",
    "ROBUST_MODES",
    "ROBUST_SCHEDULES",
    "Components",
    "Tolerances",
    "components",
    "design_of_recipe",
    "sample",
    # propagation
    "Contribution",
    "Linearised",
    "MonteCarlo",
    "Perturbed",
    "SensitivityRow",
    "Spread",
    "boundary_matrix",
    "flat_outputs",
    "linearised",
    "linearised_map",
    "linearised_program",
    "measures_of",
    "monte_carlo",
    "monte_carlo_map",
    "monte_carlo_program",
    "output_names",
    "perturbed",
    "perturbed_table",
    "sensitivity",
    "spread",
    # analysis
    "Analysis",
    "Timing",
    "analyse",
    # robust
    "ROBUST_FTOL",
    "Comparison",
    "RobustProblem",
    "comparison",
    "robust_design",
]
