"""Parametric recipes: closed solids at the sizes asked for, and one-sentence parameter errors."""

from __future__ import annotations

import numpy as np
import pytest

from rrg_cli.geometry.recipes import RECIPES, RecipeError, build_recipe, canonical_recipe

EXAMPLES = {
    "box": {"size": [0.05, 0.08, 0.21]},
    "cylinder": {"radius": 0.033, "height": 0.122},
    "tube": {"outer_radius": 0.05, "inner_radius": 0.038, "height": 0.048},
    "bowl": {"top_radius": 0.08, "bottom_radius": 0.05, "height": 0.065, "wall": 0.008, "bottom": 0.01},
    "cup": {"top_radius": 0.036, "bottom_radius": 0.028, "height": 0.095, "wall": 0.003, "bottom": 0.004},
    "teacup": {
        "top_radius": 0.09, "bottom_radius": 0.065, "height": 0.14, "wall": 0.006, "bottom": 0.008,
        "handle_radius": 0.045, "handle_thickness": 0.01, "handle_height": 0.07, "handle_offset": 0.03,
    },
    "pitcher": {
        "radius": 0.065, "height": 0.25, "wall": 0.004, "bottom": 0.005, "handle_gap": 0.065,
        "handle_width": 0.018, "handle_depth": 0.014, "handle_bottom": 0.08, "handle_top": 0.24,
    },
    "cooler": {"size": [0.30, 0.20, 0.22], "handle_height": 0.11, "handle_length": 0.14, "handle_radius": 0.0125, "post_radius": 0.01},
    "power_drill": {
        "battery_size": [0.11, 0.08, 0.075], "battery_offset": 0.02, "handle_radius": 0.02, "handle_length": 0.12,
        "motor_radius": 0.03, "motor_length": 0.20, "motor_rear": 0.04, "chuck_radius": 0.02, "chuck_length": 0.05,
    },
}


def one_sentence(msg: str) -> bool:
    return "\n" not in msg and ". " not in msg


def build(kind, **over):
    return build_recipe({"kind": kind, **EXAMPLES[kind], **over})


def section_width(mesh, z, axis):
    """Extent along ``axis`` of the mesh cut by the plane at height z."""
    s = mesh.section(plane_origin=[0, 0, z], plane_normal=[0, 0, 1])
    v = s.vertices
    return v[:, axis].max() - v[:, axis].min()


@pytest.mark.parametrize("kind", sorted(EXAMPLES))
def test_every_recipe_is_one_closed_solid_on_the_table(kind):
    m = build(kind)
    assert m.is_watertight and m.is_volume
    assert m.body_count == 1  # overlapping parts were unioned
    assert m.bounds[0][2] == pytest.approx(0.0, abs=1e-9)


def test_every_registered_recipe_has_an_example():
    assert set(RECIPES) - {"ring"} == set(EXAMPLES)


def test_box_cylinder_tube_dimensions():
    assert build("box").extents == pytest.approx([0.05, 0.08, 0.21])
    can = build("cylinder")
    assert can.extents == pytest.approx([0.066, 0.066, 0.122], abs=1e-3)
    assert can.volume == pytest.approx(np.pi * 0.033**2 * 0.122, rel=0.01)
    tape = build("tube")
    assert tape.volume == pytest.approx(np.pi * (0.05**2 - 0.038**2) * 0.048, rel=0.01)
    assert not tape.contains([[0.0, 0.0, 0.024]])[0]  # the hole is open


@pytest.mark.parametrize("kind", ["bowl", "cup"])
def test_vessels_are_open_and_walled(kind):
    m = build(kind)
    p = EXAMPLES[kind]
    assert m.extents[2] == pytest.approx(p["height"])
    assert m.extents[0] == pytest.approx(2 * p["top_radius"], abs=1e-3)
    inside_cavity = [0.0, 0.0, (p["bottom"] + p["height"]) / 2]
    in_wall = [p["top_radius"] - p["wall"] / 2, 0.0, p["height"] - 0.002]
    in_floor = [0.0, 0.0, p["bottom"] / 2]
    assert list(m.contains([inside_cavity, in_wall, in_floor])) == [False, True, True]


def test_teacup_handle_is_thin_and_on_its_side():
    m = build("teacup")
    p = EXAMPLES["teacup"]
    r = p["bottom_radius"] + (p["top_radius"] - p["bottom_radius"]) * p["handle_height"] / p["height"]
    y_out = -(r + p["handle_offset"] + p["handle_radius"])  # outer arc of the ring, azimuth -y
    assert m.bounds[0][1] == pytest.approx(y_out - p["handle_thickness"] / 2, abs=1e-3)
    # ~1 cm thick: points 4 mm either side of the arc's centre line are in, 7 mm are out
    z = p["handle_height"]
    assert list(m.contains([[0, y_out, z], [0.004, y_out, z], [0, y_out + 0.004, z]])) == [True, True, True]
    assert list(m.contains([[0.007, y_out, z], [0, y_out + 0.007, z]])) == [False, False]
    # the loop is open between handle and cup
    assert not m.contains([[0, -(r + 0.02), z]])[0]


def test_pitcher_is_brita_sized_with_a_thin_d_handle():
    m = build("pitcher")
    p = EXAMPLES["pitcher"]
    assert m.extents[2] == pytest.approx(0.25)
    y_bar = -(p["radius"] + p["handle_gap"] + p["handle_depth"] / 2)
    z = (p["handle_bottom"] + p["handle_top"]) / 2
    assert m.contains([[0, y_bar, z]])[0]
    assert not m.contains([[0, y_bar + 0.01, z], [0.012, y_bar, z], [0, -p["radius"] - 0.03, z]]).any()


def test_cooler_has_a_raised_bar():
    m = build("cooler")
    assert m.extents == pytest.approx([0.30, 0.20, 0.22 + 0.11 + 0.0125], abs=1e-3)
    assert m.contains([[0.0, 0.0, 0.33]])[0] and not m.contains([[0.0, 0.0, 0.28]])[0]  # gap under the bar


def test_power_drill_stands_on_battery_with_4cm_handle():
    m = build("power_drill")
    p = EXAMPLES["power_drill"]
    bz = p["battery_size"][2]
    # the footprint on the table is the battery block
    assert section_width(m, 0.005, 0) == pytest.approx(p["battery_size"][0], abs=1e-3)
    # a ~4 cm vertical handle on the z axis, mid-height
    z_mid = bz + p["handle_length"] / 2
    assert section_width(m, z_mid, 1) == pytest.approx(0.04, abs=1e-3)
    assert m.contains([[0, 0, z_mid]])[0] and not m.contains([[0.03, 0, z_mid]])[0]
    # motor body on top pointing +x, chuck at the front
    z_motor = bz + p["handle_length"] + p["motor_radius"]
    assert m.contains([[0.15, 0, z_motor], [0.20, 0, z_motor]]).all()
    assert m.bounds[1][0] == pytest.approx(p["motor_length"] - p["motor_rear"] + p["chuck_length"], abs=1e-3)


@pytest.mark.parametrize(
    "recipe, field",
    [
        ({"kind": "sphere", "radius": 0.1}, "kind"),
        ({"radius": 0.1}, "kind"),
        ({"kind": "cylinder", "radius": 0.03, "height": 0.1, "colour": "red"}, "colour"),
        ({"kind": "cylinder", "radius": 0.03}, "height"),
        ({"kind": "cylinder", "radius": -0.03, "height": 0.1}, "radius"),
        ({"kind": "cylinder", "radius": 0.0, "height": 0.1}, "radius"),
        ({"kind": "cylinder", "radius": "big", "height": 0.1}, "radius"),
        ({"kind": "cylinder", "radius": True, "height": 0.1}, "radius"),
        ({"kind": "cylinder", "radius": 33, "height": 122}, "radius"),  # millimetres by mistake
        ({"kind": "box", "size": [0.1, 0.2]}, "size"),
        ({"kind": "box", "size": [0.1, 0.2, 0]}, "size"),
        ({"kind": "tube", "outer_radius": 0.03, "inner_radius": 0.04, "height": 0.05}, "inner_radius"),
        ({**EXAMPLES["bowl"], "kind": "bowl", "wall": 0.09}, "wall"),
        ({**EXAMPLES["cup"], "kind": "cup", "bottom": 0.2}, "bottom"),
        ({**EXAMPLES["teacup"], "kind": "teacup", "handle_height": 0.13}, "handle_height"),
        ({**EXAMPLES["teacup"], "kind": "teacup", "handle_offset": 0.05}, "handle_offset"),
        ({**EXAMPLES["pitcher"], "kind": "pitcher", "handle_top": 0.3}, "handle_top"),
        ({**EXAMPLES["cooler"], "kind": "cooler", "handle_length": 0.5}, "handle_length"),
        ({**EXAMPLES["power_drill"], "kind": "power_drill", "handle_radius": 0.05}, "handle_radius"),
        ({**EXAMPLES["power_drill"], "kind": "power_drill", "motor_rear": 0.3}, "motor_rear"),
        ({**EXAMPLES["power_drill"], "kind": "power_drill", "chuck_radius": 0.04}, "chuck_radius"),
    ],
)
def test_recipe_errors_name_the_parameter_in_one_sentence(recipe, field):
    with pytest.raises(RecipeError) as err:
        build_recipe(recipe)
    e = err.value
    assert e.field == field
    assert one_sentence(e.problem + "; " + e.fix), str(e)


def test_canonical_recipe_fills_defaults_and_ignores_key_order():
    a = canonical_recipe({"kind": "teacup", **EXAMPLES["teacup"]})
    b = canonical_recipe(dict(reversed(list({"kind": "teacup", **EXAMPLES["teacup"]}.items()))))
    assert a == b and a["handle_azimuth"] == pytest.approx(-np.pi / 2)
    assert canonical_recipe({"kind": "ring", **EXAMPLES["tube"]})["kind"] == "tube"

