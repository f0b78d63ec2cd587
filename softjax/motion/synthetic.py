"""Synthetic motion recordings from a documented hand model (the source's recordings are not public).

How a recording is made (:func:`synthetic_recording`; the shipped ``designs/*_recording.csv`` are exactly
``python -m softjax.motion.synthetic --digit index|thumb --out FILE``):

1. **Links** (joint to joint, rigid): index finger 89, 46, 27, 26 mm (wrist side to MCP, MCP-PIP, PIP-DIP,
   DIP-tip: the large hand of the source's glove table, docs/physics.md section 6); thumb 42.5, 34, 28 mm
   from its first joint (the link lengths of the source's published thumb design, section 5).
2. **Joint angles** move from an open hand to a grasp and back: index MCP, PIP, DIP from 8, 10, 5 deg
   to 52, 56, 38 deg (the same table's grasp of a 50.8 mm cylinder); thumb's three joints from 5, 5, 5 to
   25, 50, 38 deg while it twists from 0 to 30 deg. Each joint follows a minimum-jerk profile
   (10 u^3 - 15 u^4 + 6 u^5): hold open 0.5 s, close in 1.5 s (the distal joints start 0.1 s and 0.2 s
   later, as in a natural grasp), hold closed 0.5 s, open in 1.5 s (same delays), hold open 0.3 s: 4.7 s
   in all, sampled at 100 Hz (471 samples).
3. **Positions**: the stick figure of those links and angles (:func:`softjax.actuator.chain.skeleton`, the
   same walker the designer uses), base (wrist sensor) at the origin, along +x, bending towards -z.
4. **Noise**: independent Gaussian noise of 0.2 mm standard deviation on every coordinate (the order of an
   electromagnetic tracker's sample-to-sample jitter; its static accuracy, about 1 mm, is mostly a slowly
   varying field distortion that no filter removes and that is not modelled here), NumPy
   ``default_rng(seed)`` with seed 2026 for the index
   finger and 2027 for the thumb.

:func:`truth` gives the noise-free measures at any time, for tests.
"""

from __future__ import annotations

import argparse
from typing import NamedTuple

import numpy as np

from softjax.actuator.chain import skeleton
from softjax.motion.recording import FINGER_SENSORS, THUMB_SENSORS, Recording, write_csv

__all__ = ["HandModel", "INDEX", "THUMB", "MODELS", "truth", "synthetic_recording", "main"]


class HandModel(NamedTuple):
    """A digit's motion model (see the module docstring)."""

    name: str
    sensors: tuple
    first_link: str
    links_mm: tuple
    open_deg: tuple
    closed_deg: tuple
    twist_closed_deg: float
    delays_s: tuple
    seed: int


INDEX = HandModel("index", FINGER_SENSORS, "base", (89.0, 46.0, 27.0, 26.0), (8.0, 10.0, 5.0),
                  (52.0, 56.0, 38.0), 0.0, (0.0, 0.1, 0.2), 2026)
THUMB = HandModel("thumb", THUMB_SENSORS, "first_joint", (42.5, 34.0, 28.0), (5.0, 5.0, 5.0),
                  (25.0, 50.0, 38.0), 30.0, (0.0, 0.1, 0.2), 2027)
MODELS = {"index": INDEX, "thumb": THUMB}

HOLD_S, MOVE_S, RATE_HZ, NOISE_MM = 0.5, 1.5, 100.0, 0.2
DURATION_S = 2 * HOLD_S + 2 * MOVE_S + HOLD_S + 0.2  # 4.7 s


def _min_jerk(u):
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def _progress(t, delay):
    """0 (open) .. 1 (closed) at times t for a joint starting ``delay`` s late."""
    close = _min_jerk((t - HOLD_S - delay) / MOVE_S)
    t_open = HOLD_S + MOVE_S + 0.2 + HOLD_S  # the last joint has closed by HOLD_S + 0.2 + MOVE_S
    return close - _min_jerk((t - t_open - delay) / MOVE_S)


def truth(model: HandModel, t):
    """Noise-free (links_mm (T, n_links), bends_deg (T, n_joints), twist_deg (T,)) at times t (s)."""
    t = np.atleast_1d(np.asarray(t, float))
    o, c = np.asarray(model.open_deg), np.asarray(model.closed_deg)
    u = np.stack([_progress(t, d) for d in model.delays_s], axis=1)
    bends = o + (c - o) * u
    twist = model.twist_closed_deg * u[:, 0]
    links = np.broadcast_to(np.asarray(model.links_mm, float), (len(t), len(model.links_mm)))
    return links, bends, twist


def synthetic_recording(model: HandModel = INDEX, noise_mm: float = NOISE_MM, rate_hz: float = RATE_HZ,
                        seed: int | None = None) -> Recording:
    """The recording of the module docstring (``noise_mm = 0`` gives the exact positions)."""

    t = np.arange(0.0, DURATION_S + 1e-9, 1.0 / rate_hz)
    links, bends, twist = truth(model, t)
    def sensors(k):
        tw = np.full(bends.shape[1], twist[k])
        if model.first_link == "base":
            return skeleton(links[k], bends[k], tw, "base")
        # a thumb: a zero-length base link, so the twist before the first joint turns the whole digit
        # in the hand frame (skeleton's "first_joint" draws it in the first joint's own frame)
        return skeleton(np.concatenate([[0.0], links[k]]), bends[k], tw, "base")[1:]

    pts = np.stack([sensors(k) for k in range(len(t))])
    rng = np.random.default_rng(model.seed if seed is None else seed)
    pts = pts + noise_mm * rng.standard_normal(pts.shape)
    return Recording(t, model.sensors, pts, f"synthetic {model.name} (softjax.motion.synthetic)")


def _what(model: HandModel) -> str:
    digit = "thumb" if model.name == "thumb" else f"{model.name} finger"
    return ("an " if digit[0] in "aeiou" else "a ") + digit


def comments(model: HandModel) -> list[str]:
    """The provenance lines written at the top of the CSV."""
    return [
        f"SYNTHETIC recording of {_what(model)} opening and closing (not a measurement).",
        f"Made by: python -m softjax.motion.synthetic --digit {model.name} --out FILE",
        f"Links (joint to joint, rigid) {', '.join(f'{v:g}' for v in model.links_mm)} mm; joint angles "
        f"{', '.join(f'{v:g}' for v in model.open_deg)} deg (open) to "
        f"{', '.join(f'{v:g}' for v in model.closed_deg)} deg (grasp)"
        + (f", twist 0 to {model.twist_closed_deg:g} deg" if model.twist_closed_deg else "") + ";",
        f"minimum-jerk motion: hold {HOLD_S:g} s, close in {MOVE_S:g} s (joint delays "
        f"{', '.join(f'{d:g}' for d in model.delays_s)} s), hold, open, hold; {RATE_HZ:g} Hz;",
        "positions from softjax.actuator.chain.skeleton (wrist sensor at the origin, along +x, bending to "
        "-z) "
        f"plus Gaussian noise sd {NOISE_MM:g} mm per coordinate (numpy default_rng seed {model.seed}).",
        "Sources of the sizes: see the docstring of softjax.motion.synthetic.",
    ]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="write a synthetic motion recording (CSV, mm, s)")
    ap.add_argument("--digit", choices=sorted(MODELS), default="index")
    ap.add_argument("--out", required=True, help="CSV file to write")
    a = ap.parse_args(argv)
    model = MODELS[a.digit]
    path = write_csv(synthetic_recording(model), a.out, comments(model))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
