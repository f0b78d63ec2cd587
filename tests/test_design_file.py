"""Design files: the shipped ones parse; every kind of mistake names the file and the key."""

import re
from pathlib import Path

import numpy as np
import pytest

from softjax.actuator import designfile
from softjax.core.errors import DesignFileError

ROOT = Path(__file__).resolve().parents[1]
INDEX = ROOT / "designs" / "index_finger.toml"


def test_shipped_files_parse():
    df = designfile.load(INDEX)
    assert df.actuator.kinds == ("extending", "bending", "extending", "bending", "bending", "extending")
    assert df.actuator.first_link == "base" and df.actuator.follow == "top"
    assert set(df.targets) == {"default", "grasp"} and df.targets["default"].n == 4
    assert "forward model" in df.targets["default"].provenance
    th = designfile.load(ROOT / "designs" / "thumb.toml")
    assert th.actuator.first_link == "first_joint" and np.shape(th.targets["default"].twists_deg) == (4, 3)
    # published designs are recorded (docs/physics.md section 5)
    assert [s.published_length_mm for s in df.actuator.segments] == [70, 22, 22, 28, 15, 15]
    assert [s.published_alpha_deg for s in th.actuator.segments] == [5, 5, 41, 5, 50, 5, 47]


def _write(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


def _mutate(tmp_path, old, new, count=1):
    text = INDEX.read_text()
    assert old in text, old
    return _write(tmp_path, text.replace(old, new, count))


@pytest.mark.parametrize(
    "old,new,key",
    [
        ("bending_mu_kpa = 78.0", 'bending_mu_kpa = 78.0\ncolour = "red"', "materials.colour"),
        ("alpha_deg = [5.0, 50.0]", "alpha_deg = [5.0, 50.0]\nalpha_max_deg = 3", "bounds.alpha_max_deg"),
        ('name = "mcp"', 'name = "mcp"\nlenght_mm = 3', "segments[1].lenght_mm"),
    ],
)
def test_unknown_key(tmp_path, old, new, key):
    with pytest.raises(DesignFileError, match=re.escape(f"unknown key '{key}'")) as e:
        designfile.load(_mutate(tmp_path, old, new))
    assert "bad.toml" in str(e.value)


@pytest.mark.parametrize(
    "old,new,key,unit",
    [
        ("Ri_mm = 6.35", "Ri_cm = 0.635", "materials.Ri_cm", "cm"),
        ("pressure_kpa = [0.0, 80.0]", "pressure_bar = [0.0, 0.8]", "bounds.pressure_bar", "bar"),
        ("length_mm = 10 ", "length_m = 0.01 ", "segments[1].length_m", "m"),
        ("alpha_deg = 5 ", "alpha_rad = 0.087 ", "segments[0].alpha_rad", "rad"),
    ],
)
def test_wrong_unit(tmp_path, old, new, key, unit):
    with pytest.raises(DesignFileError, match=re.escape(f"key '{key}' has the wrong unit '{unit}'")) as e:
        designfile.load(_mutate(tmp_path, old, new))
    assert "bad.toml" in str(e.value)


@pytest.mark.parametrize(
    "old,new,key",
    [
        ('follow = "top"', "", "follow"),
        ('type = "bending"', "", "segments[1].type"),
        ("bend_angles_deg = [", "bend_angles = [", "targets.bend_angles_deg"),
    ],
)
def test_missing_key(tmp_path, old, new, key):
    with pytest.raises(DesignFileError) as e:
        designfile.load(_mutate(tmp_path, old, new))
    msg = str(e.value)
    assert "bad.toml" in msg and (f"missing key '{key}'" in msg or "unknown key" in msg)


def test_inconsistent_layout_and_values(tmp_path):
    # a bending segment turned into an extending one: 2 joints, targets have 3
    with pytest.raises(DesignFileError, match=r"targets.link_lengths_mm.*has 4 links.*layout has 3"):
        designfile.load(
            _mutate(tmp_path, 'type = "bending"\nname = "dip"', 'type = "extending"\nname = "dip"')
        )
    with pytest.raises(DesignFileError, match=r"segments\[1\].type.*'bendy'"):
        designfile.load(_mutate(tmp_path, 'type = "bending"', 'type = "bendy"'))
    with pytest.raises(
        DesignFileError, match=r"segments\[1\].length_mm.*outside the allowed range \[10, 30\]"
    ):
        designfile.load(_mutate(tmp_path, "length_mm = 10 ", "length_mm = 45 "))
    with pytest.raises(DesignFileError, match=r"bounds.alpha_deg.*lo < hi"):
        designfile.load(_mutate(tmp_path, "alpha_deg = [5.0, 50.0]", "alpha_deg = [50.0, 5.0]"))
    with pytest.raises(DesignFileError, match=r"segments\[0\].alpha_deg.*finite number"):
        designfile.load(_mutate(tmp_path, "alpha_deg = 5 ", 'alpha_deg = "five" '))
    with pytest.raises(DesignFileError, match=r"materials.elastomer"):
        designfile.load(_mutate(tmp_path, 'elastomer = "Dragon Skin 10"', 'elastomer = "Kevlar fibre"'))
    with pytest.raises(DesignFileError, match=r"bad.toml: not valid TOML"):
        designfile.load(_write(tmp_path, "name = [unclosed"))
    with pytest.raises(DesignFileError, match=r"no target set 'nope'"):
        designfile.load(INDEX).problem(None, "nope")


def test_twisting_layout_requires_twist_targets(tmp_path):
    text = (ROOT / "designs" / "thumb.toml").read_text()
    i = text.index("twist_angles_deg = [")
    with pytest.raises(DesignFileError, match=r"missing key 'targets.twist_angles_deg'"):
        designfile.load(_write(tmp_path, text[:i]))


@pytest.mark.parametrize("method", ["adam", "bfgs", "LM"])
def test_optimiser_method_outside_the_allowed_ones_is_refused(tmp_path, method):
    with pytest.raises(DesignFileError, match=re.escape(f"key 'optimiser.method' = '{method}'")) as e:
        designfile.load(_mutate(tmp_path, 'method = "lm"', f'method = "{method}"'))
    assert "allowed: lm, lbfgsb" in str(e.value) and "bad.toml" in str(e.value)
    assert designfile.load(_mutate(tmp_path, 'method = "lm"', 'method = "lbfgsb"')).method == "lbfgsb"


def test_toml_parser_is_tomllib_or_tomli_by_python_version():
    import sys

    from softjax.io import toml as _toml

    expected = "tomllib" if sys.version_info >= (3, 11) else "tomli"
    assert _toml.tomllib.__name__ == designfile.tomllib.__name__ == expected
    # the defaults of the materials are the thesis values of softjax.core.defaults
    from softjax.actuator.segments import Materials
    from softjax.core import defaults

    m = Materials()
    assert (m.Ri_mm, m.wall_mm, m.fibre_layer_mm, m.fibre_density, m.bending_mu_kpa, m.phi_bar_deg) == (
        defaults.RI_MM, defaults.WALL_MM, defaults.FIBRE_LAYER_MM, defaults.FIBRE_DENSITY,
        defaults.BENDING_MU_KPA, defaults.PHI_BAR_DEG)
