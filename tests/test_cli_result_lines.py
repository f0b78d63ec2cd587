"""Every command ends with one ``RESULT:`` line whose numbers agree with what the command wrote.

``demo``, ``map``, ``glove``, ``targets`` and ``tolerance`` each run once in this process
(``softjax.cli.main``, short options as in tests/test_readme.py, ``--quiet`` where the command has it: the
RESULT line is printed all the same); the last non-empty stdout line must start with ``RESULT:`` and its
numbers are parsed and compared, to the printed precision, with the command's files (map NPZ,
glove.json, targets.json, tolerance.json) or, for ``demo`` (which writes only a PNG), with its printed
table and an independent :func:`softjax.tube.ramp` of the same tube.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from softjax import cli

ROOT = Path(__file__).resolve().parents[1]
NUM = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


@pytest.fixture(autouse=True)
def _in_process(monkeypatch):
    """In-process runs: keep pytest's own Ctrl-C handling and draw off-screen."""
    import softjax.io.outputs as outputs

    monkeypatch.setattr(outputs, "install_interrupt_handler", lambda *a, **k: None)
    monkeypatch.setenv("MPLBACKEND", "Agg")


def _run(capsys, argv) -> tuple[str, list[str]]:
    """Run ``softjax argv``; exit 0; returns (the RESULT line, every stdout line)."""
    capsys.readouterr()
    rc = cli.main(argv)
    lines = [ln for ln in capsys.readouterr().out.splitlines() if ln.strip()]
    assert rc == 0, lines[-5:]
    last = lines[-1]
    assert last.startswith("RESULT: "), f"last line is not the RESULT line: {last!r}"
    assert sum(ln.startswith("RESULT:") for ln in lines) == 1, "one RESULT line only"
    assert len(last) <= 220, f"RESULT line too long ({len(last)} characters): {last}"
    return last, lines


def _match(pattern, line):
    m = re.fullmatch(pattern, line)
    assert m, f"RESULT line does not read as expected:\n  {line}\n  pattern: {pattern}"
    return m


def _close(printed: str, value: float, decimals: int) -> None:
    """``printed`` (a number with ``decimals`` decimals) is ``value`` rounded."""
    assert abs(float(printed) - value) <= 0.5 * 10.0 ** -decimals * (1 + 1e-9) + 1e-12, (printed, value)


def _close_sig(printed: str, value: float, digits: int) -> None:
    """``printed`` is ``value`` to ``digits`` significant digits."""
    tol = 0.5 * 10.0 ** (math.floor(math.log10(abs(value))) - digits + 1) if value else 1e-12
    assert abs(float(printed) - value) <= tol * (1 + 1e-9), (printed, value)


# ------------------------------------------------------------------------------------------------ demo
def test_demo_result_line(capsys, tmp_path):
    out = tmp_path / "demo"
    line, lines = _run(capsys, ["demo", "--alpha", "30", "--pmax", "50", "--out", str(out)])
    assert (out / "tube_demo.png").is_file()
    m = _match(rf"RESULT: at ({NUM}) kPa \(highest ok step\) lambda_z ({NUM}), ri ({NUM}) mm, "
               rf"ro/Ro ({NUM}), twist ({NUM}) deg/mm; limit pressure ({NUM}) kPa; (\d+) of (\d+) states ok",
               line)
    p, lam, ri, ro_rel, tau, limit, n_ok, n = m.groups()
    # the printed table: that row, and the count of ok rows
    rows = [ln.split() for ln in lines if re.match(r"\s+\d+\.\d\d\s", ln)]
    assert len(rows) == int(n) == 13
    ok_rows = [r for r in rows if r[-1] == "ok"]
    assert len(ok_rows) == int(n_ok) and 0 < int(n_ok) < int(n)
    assert ok_rows[-1][:5] == [p, lam, ri, ro_rel, tau]
    assert f"P_max = {limit} kPa" in "\n".join(lines)
    # an independent computation of the same tube and ramp
    import jax
    import jax.numpy as jnp

    from softjax import tube
    from softjax.core import units

    params = tube.make_params(alpha_deg=(30.0,), Ri=6.35, wall=2.0, elastomer="Dragon Skin 10")
    pk = np.linspace(0.0, 50.0, 13)
    states, lp = jax.jit(tube.ramp)(params, units.kpa_to_mpa(jnp.asarray(pk)))
    ok = np.asarray(states.ok)
    i = int(np.flatnonzero(ok)[-1])
    assert int(ok.sum()) == int(n_ok)
    _close(p, pk[i], 2)
    _close(lam, float(states.lambda_z[i]), 4)
    _close(ri, float(states.ri[i]), 4)
    _close(ro_rel, float(states.ro[i]) / float(tube.reference_radii(params)[2]), 4)
    _close(tau, float(units.rad_to_deg(states.tau[i])), 5)
    assert bool(lp.found)
    _close_sig(limit, float(units.mpa_to_kpa(lp.load)), 4)
    assert float(limit) < 50.0  # the ramp runs past the limit: the steps above it are not ok


# ------------------------------------------------------------------------------------------------- map
def test_map_result_line(capsys, tmp_path):
    out = tmp_path / "map"
    line, _ = _run(capsys, ["map", "extension", "--out", str(out), "--x", "0", "90", "4",
                            "--y", "0", "40", "4", "--quiet"])
    m = _match(rf"RESULT: (\w+) from ({NUM}) to ({NUM}) \(dimensionless\) over the (\d+) of (\d+) ok cells "
               rf"\((\w+) ({NUM})\.\.({NUM}) deg x (\w+) ({NUM})\.\.({NUM}) kPa\); (.*)", line)
    name, lo, hi, k, n, xn, x0, x1, yn, y0, y1, masked = m.groups()
    with np.load(out / "map_extension.npz") as z:
        meta = json.loads(str(z["meta"]))
        data = z[meta["primary"]]
        mask = z["beyond_limit"] | z["not_converged"] | z["inadmissible"]
        past, inadm, nconv = (int(z[k].sum()) for k in ("beyond_limit", "inadmissible", "not_converged"))
        x, y = z[meta["x_name"]], z[meta["y_name"]]
    assert name == meta["primary"] == "lambda_z" and meta["units"][name] == "-"
    assert (xn, yn) == (meta["x_name"], meta["y_name"]) == ("alpha", "pressure")
    assert [float(v) for v in (x0, x1, y0, y1)] == [x.min(), x.max(), y.min(), y.max()]
    assert int(n) == data.size == 16 and int(k) == int((~mask).sum())
    _close_sig(lo, float(data[~mask].min()), 4)
    _close_sig(hi, float(data[~mask].max()), 4)
    assert past > 0, "this grid reaches past the limit point"
    reasons = ", ".join(f"{c} {w}" for c, w in ((past, "past the limit point"), (inadm, "not admissible"),
                                                (nconv, "not converged")) if c)
    assert masked == f"{int(mask.sum())} cells masked ({reasons})"
    assert int(mask.sum()) == int(n) - int(k)
    # the seconds are the command's (measured around the map), written beside the states as before
    keys = list(meta)
    assert keys.index("seconds") + 1 == keys.index("states") == keys.index("states_per_second") - 1
    assert meta["seconds"] > 0 and np.isclose(meta["states_per_second"], meta["states"] / meta["seconds"])


# ----------------------------------------------------------------------------------------------- glove
def test_glove_result_line(capsys, tmp_path):
    out = tmp_path / "glove"
    line, _ = _run(capsys, ["glove", str(ROOT / "designs" / "glove.toml"), "--out", str(out), "--no-plots",
                            "--quiet"])
    g = json.loads((out / "glove.json").read_text(encoding="utf-8"))
    fingers = g["fingers"]
    bends = ", ".join(rf"(\w+) ({NUM})/({NUM})" for _ in fingers)
    m = _match(rf"RESULT: shared width ({NUM}) mm at ({NUM}) kPa; bend/needed {bends} deg/mm; "
               rf"thumb err twist/bend ({NUM})/({NUM}) deg \(plain ({NUM})/({NUM})\); (.*)", line)
    gr = m.groups()
    assert g["shared_width_mm"] is not None  # designs/glove.toml: one sheet
    _close(gr[0], g["shared_width_mm"], 3)
    for f in fingers:
        _close(gr[0], f["width_mm"], 3)
        _close(gr[1], f["operating_pressure_kpa"], 1)
    for j, f in enumerate(fingers):
        name, got, need = gr[2 + 3 * j: 5 + 3 * j]
        assert name == f["name"]
        _close(got, f["bend_per_length_deg_per_mm"], 3)
        _close(need, f["required_bend_per_length_deg_per_mm"], 3)
    assert g["thumb_twist"]["optimiser"]["wall_s"] > 0  # timed by the glove's driver, not the thumb's
    cmp = g["thumb_twist"]["comparison"]  # the twisting thumb's max errors, then the plain thumb's
    for k, key in enumerate(("max_twist_error_deg", "max_bend_error_deg")):
        _close(gr[-5 + k], cmp[key]["twisting"], 1)
        _close(gr[-3 + k], cmp[key]["plain"], 1)
    assert max(cmp["max_link_error_mm"].values()) < 0.05  # so the line leaves the links out
    # the verdict, from glove.json alone
    req = g["requirements"]
    lo, hi = req["width_range_mm"]
    met = all(f["bend_per_length_deg_per_mm"] >= f["required_bend_per_length_deg_per_mm"] * (1 - 1e-6)
              and f["operating_pressure_kpa"] <= req["pressure_limit_kpa"] * (1 + 1e-9)
              and lo - 1e-9 <= f["width_mm"] <= hi + 1e-9 and f["stable"] and f["converged"]
              for f in fingers)
    assert met and gr[-1] == "every requirement met"


# --------------------------------------------------------------------------------------------- targets
def test_targets_result_line(capsys, tmp_path):
    out = tmp_path / "targets"
    line, _ = _run(capsys, ["targets", str(ROOT / "designs" / "index_finger_recording.csv"), "--finger",
                            "index", "--configurations", "4", "--design",
                            str(ROOT / "designs" / "index_finger.toml"), "--out", str(out), "--no-plots"])
    m = _match(rf"RESULT: (\d+) configurations for the (\w+) \(({NUM})-({NUM}) s\): bends ({NUM})\.\.({NUM}) "
               rf"deg, links ({NUM})\.\.({NUM}) mm; written as \[target_sets\.(\w+)\] to (\S+), appended to "
               r"(\S+)", line)
    n, finger, t0, t1, b0, b1, l0, l1, name, table, design = m.groups()
    t = json.loads((out / "targets.json").read_text(encoding="utf-8"))
    bends, links = np.asarray(t["bend_angles_deg"]), np.asarray(t["link_lengths_mm"])
    assert int(n) == len(bends) == len(links) == len(t["selection"]["time_s"]) == 4
    assert finger == "index" and name == "recording" and t["twist_angles_deg"] is None
    _close(t0, t["selection"]["time_s"][0], 3)
    _close(t1, t["selection"]["time_s"][-1], 3)
    _close(b0, bends.min(), 2)
    _close(b1, bends.max(), 2)
    _close(l0, links.min(), 2)
    _close(l1, links.max(), 2)
    assert table == "targets.toml" and design == "index_finger.toml"
    assert "[target_sets.recording]" in (out / table).read_text(encoding="utf-8")
    assert "[target_sets.recording]" in (out / design).read_text(encoding="utf-8")


# ------------------------------------------------------------------------------------------- tolerance
def test_tolerance_result_line(capsys, tmp_path):
    out = tmp_path / "tolerance"
    line, _ = _run(capsys, ["tolerance", str(ROOT / "designs" / "index_finger.toml"), "--out", str(out),
                            "--samples", "20", "--no-plots", "--quiet"])
    t = json.loads((out / "tolerance.json").read_text(encoding="utf-8"))
    m = _match(r"RESULT: largest 1 sigma over (\d+) configurations, linearised / Monte Carlo: (.*); "
               r"(\d+) of (\d+) Monte Carlo samples feasible", line)
    n_cfg, body, k, n = m.groups()
    assert int(n_cfg) == len(t["configurations"]) and int(n) == t["samples"] == 20
    assert int(k) == t["feasible_samples"] and t["nominal_ok"]
    parts = body.split("; ")
    quantities = list(dict.fromkeys(o["quantity"] for c in t["configurations"] for o in c["outputs"]))
    assert [p.split(" ", 1)[0] for p in parts] == quantities and {"link", "bend"} <= set(quantities)
    for q, part in zip(quantities, parts):
        rows = [(o["sd_linearised"], o["sd_monte_carlo"], o["name"], c["pressure_kpa"], o["unit"])
                for c in t["configurations"] for o in c["outputs"] if o["quantity"] == q]
        unit = rows[0][4]
        assert unit == {"link": "mm", "bend": "deg", "twist": "deg"}[q]
        pm = _match(rf"{q} ({NUM}) {unit} \((.+) at ({NUM}) kPa\) / ({NUM}) {unit}", part)
        lin, where, p, mc = pm.groups()
        big = max(rows, key=lambda r: r[0])
        _close_sig(lin, big[0], 3)
        assert where == big[2]
        _close(p, big[3], 1)
        _close_sig(mc, max(r[1] for r in rows), 3)
        assert float(lin) > 0 and float(mc) > 0


def test_glove_exit_code_is_1_when_a_requirement_is_missed():
    # the exit code follows the RESULT line's verdict: 0 every requirement met, 1 one missed
    from types import SimpleNamespace as NS

    from softjax.cli import glove as cli_glove

    spec = NS(width_range_mm=(10.0, 15.0), pressure_limit_kpa=240.0)
    op = NS(omega_deg_per_mm=1.9, pressure_kpa=200.0, width_mm=12.0, stable=True, converged=True)
    finger = NS(name="index", op=op, required_omega_deg_per_mm=1.8)
    design = NS(spec=spec, fingers=[finger])
    assert cli_glove.unmet(design) == [] and cli_glove.exit_code(design) == 0
    finger.required_omega_deg_per_mm = 2.0
    assert cli_glove.unmet(design) == ["index bends 1.900 < 2.000 deg/mm"]
    assert cli_glove.exit_code(design) == 1
    op.stable = False
    assert len(cli_glove.unmet(design)) == 2 and cli_glove.exit_code(design) == 1
