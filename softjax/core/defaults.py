"""The thesis geometry and fibre constants, defined once (user units: mm).

Every model's ``make_params``, the design's materials and the CLI take their defaults from here.
"""

RI_MM = 6.35
"""Inner radius of the thesis actuators, mm."""

WALL_MM = 2.0
"""Elastomer wall thickness, mm (outer elastomer radius 8.35 mm)."""

FIBRE_LAYER_MM = 8.89e-4
"""Effective thickness of the outer fibre layer, mm: a fitted value, not a physical one."""

FIBRE_DENSITY = 13.0
"""Fibres per family per unit sin|alpha| (n = 13 sin|alpha|, kept continuous)."""

PHI_BAR_DEG = 35.0
"""Neutral-axis angle of the bending tube, degrees."""

BENDING_MU_KPA = 78.0
"""Effective (fitted) modulus of the bending tube's elastomer, kPa."""

TEXTILE_THICKNESS_MM = 0.6
"""Thickness of the textile composite (knit + TPU film), mm."""

MAX_LENGTH_MM = 1000.0
"""Largest radius, wall or length a make_params accepts, mm: beyond a metre the thin-tube, small-strain
geometry of these models has no meaning, and such a value is almost always a unit mistake."""

MAX_FIBRE_DENSITY = 1000.0
"""Largest fibre_density (fibres per family per unit sin|alpha|) a make_params, a design file or a map
accepts: 1000 fibres per family round a tube of a few mm radius is already a closed sheet of fibre, and
the model's fibres are thin threads that do not touch."""

MAX_AXIS_POINTS = 10_000
"""Most points on one axis of a map (``--x LO HI N``): beyond this the cells are finer than any figure
shows."""

MAX_MAP_STATES = 4_000_000
"""Most cells in one map (x points times y points): at tens of microseconds per state on a CPU, the
largest map takes minutes; a larger one is almost always a typo in N."""

HELD_STRETCH_RANGE = (0.1, 10.0)
"""Axial stretches a blocked-extension state may hold (``tube.state(..., constraint=lambda_z)``): silicone
elastomers tear near an elongation of 900 % (lambda_z 10; Dragon Skin 10 is rated 1000 % at break), and
a tube pressed to a tenth of its length has buckled long before."""
