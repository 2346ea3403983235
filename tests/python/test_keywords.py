"""Keyword arguments and to_yaml (docs/python.md, "Keyword arguments"): every
params class takes its file's keys as keywords, a key left out keeps its
default, and to_yaml writes what from_text reads back to the same value. The
palette round trip is a hypothesis property over random valid palettes."""

import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import quadtrack as qt

# Fixed so that CTest runs are repeatable and short (RC_PARAMS' counterpart:
# HYPOTHESIS_PROFILE is not used; raise max_examples to explore).
EXAMPLES = 60

ROLES = ["obstacle", "goal", "robot", "heading"]
# Every predefined dictionary has at least 30 markers (DICT_APRILTAG_16h5).
DICTIONARIES = ["DICT_4X4_50", "DICT_5X5_100", "DICT_6X6_250", "DICT_7X7_1000",
                "DICT_ARUCO_ORIGINAL", "DICT_APRILTAG_16h5", "DICT_APRILTAG_36h11"]


def channel_range():
    """[min, max] within [0, 255] with min < max."""
    return st.tuples(st.floats(0, 254), st.floats(0, 1)).map(
        lambda t: [t[0], t[0] + (255 - t[0]) * max(t[1], 1e-3)])


@st.composite
def palettes(draw):
    """A valid palette: 1-8 classes in disjoint hue sectors (so none overlaps
    another), unique names, a robot class beside any heading class, and a
    discs or ArUco marker."""
    n = draw(st.integers(1, 8))
    sector = 360.0 / n
    classes = []
    for i in range(n):
        lo = draw(st.floats(0, 0.45)) * sector + i * sector
        hi = lo + draw(st.floats(0.05, 0.5)) * sector
        c = {"name": f"c{i}", "role": draw(st.sampled_from(ROLES)), "hue": [lo, hi],
             "saturation": draw(channel_range()), "value": draw(channel_range())}
        if draw(st.booleans()):
            c["shape"] = draw(st.sampled_from(["disc", "ball"]))
        classes.append(c)
    if any(c["role"] == "heading" for c in classes) and not any(c["role"] == "robot" for c in classes):
        classes[0]["role"] = "robot"
    keys = {"palette": classes}
    if draw(st.booleans()):
        keys["detection"] = {"min_area_px": draw(st.integers(1, 10**8))}
    if draw(st.booleans()):
        keys["robot_marker"] = {"type": "discs", "heading_offset_m": draw(st.floats(1e-3, 5))}
    else:
        keys["robot_marker"] = {"type": "aruco", "dictionary": draw(st.sampled_from(DICTIONARIES)),
                                "id": draw(st.integers(0, 29)), "side_m": draw(st.floats(1e-3, 2))}
    return keys


@settings(max_examples=EXAMPLES, deadline=None, derandomize=True)
@given(palettes())
def test_a_palette_from_keywords_reads_back_from_its_yaml(keys):
    p = qt.vision.Palette(**keys)
    text = p.to_yaml()
    assert qt.vision.Palette.from_text(text) == p
    # The file holds the keywords' values exactly (17 significant digits).
    written = yaml.safe_load(text)
    assert written["palette"][0]["hue"] == keys["palette"][0]["hue"]
    assert written["palette"][-1]["saturation"] == keys["palette"][-1]["saturation"]


def test_a_palette_keyword_left_out_keeps_the_built_in():
    default = qt.vision.Palette.default()
    assert qt.vision.Palette() == default
    p = qt.vision.Palette(detection={"min_area_px": 90})
    assert p != default
    assert yaml.safe_load(p.to_yaml())["detection"] == {"min_area_px": 90}
    assert yaml.safe_load(p.to_yaml())["palette"] == yaml.safe_load(default.to_yaml())["palette"]
    # The built-in written out is the built-in read in (and examples/config/palette.yaml).
    assert qt.vision.Palette.from_text(default.to_yaml()) == default
    assert qt.vision.Palette.from_yaml("examples/config/palette.yaml") == default


def test_partial_keywords_take_the_defaults_for_every_params_class():
    planner = yaml.safe_load(qt.PlannerParams(eta=0.2).to_yaml())["planner"]
    defaults = yaml.safe_load(qt.PlannerParams().to_yaml())["planner"]
    assert planner == {**defaults, "eta": 0.2}
    s = yaml.safe_load(qt.Scenario(goal=[5, 5]).to_yaml())
    assert s == {**yaml.safe_load(qt.Scenario().to_yaml()), "goal": [5, 5]}
    leg = yaml.safe_load(qt.Leg(controller={"dt": 0.002}).to_yaml())
    paper = yaml.safe_load(qt.Leg().to_yaml())
    assert leg["leg"] == paper["leg"] and leg["controller"] == {**paper["controller"], "dt": 0.002}
    if qt.with_physics:
        assert qt.physics.Params(kp=12.0).kp == 12.0
        assert qt.physics.Params().kv == qt.physics.Params(kp=12.0).kv


def test_keyword_messages_are_the_files():
    try:
        qt.vision.Palette(palette=[{"name": "g", "role": "wall", "hue": [100, 170],
                                    "saturation": [120, 255], "value": [80, 255]}])
    except ValueError as e:
        assert "key 'palette[0].role': expected one of 'obstacle', 'goal', 'robot', 'heading', " \
               "found 'wall'" in str(e)
    else:
        raise AssertionError("a role the palette has no name for was accepted")
    try:
        qt.PlannerParams(eta=-1)
    except ValueError as e:
        assert "key 'planner.eta'" in str(e)
    else:
        raise AssertionError("a negative eta was accepted")
