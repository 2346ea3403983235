"""quadtrack.vision against the CLI on the same images: render, detect,
calibrate camera; images as (H, W, 3) uint8 arrays seen in place."""

import numpy as np
import pytest

import quadtrack as qt
from conftest import bad_input_line, cli

SCENARIO = "examples/config/paper_scenario.yaml"
CAMERA = "examples/config/ceiling_camera.yaml"
BOARD = "tests/data/vision/left01.jpg"


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    png = tmp_path_factory.mktemp("vision") / "frame.png"
    r = cli("render", "--scenario", SCENARIO, "--camera", CAMERA, "--out", png, "--seed", 3)
    assert r.code == 0, r.err
    return png


def test_render_is_the_clis_image(frame):
    image = qt.vision.render(qt.Scenario.from_yaml(SCENARIO), qt.vision.Camera.from_yaml(CAMERA),
                             seed=3)
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    np.testing.assert_array_equal(image, qt.vision.read_image(str(frame)))


def test_detect_to_dict_is_what_the_cli_prints(frame):
    cam = qt.vision.Camera.from_yaml(CAMERA)
    image = qt.vision.read_image(str(frame))
    assert image.shape == (cam.height, cam.width, 3)
    assert not image.flags.owndata  # the decoded cv::Mat's buffer, not a copy of it
    d = qt.vision.detect(image, camera=cam)
    assert d.to_dict() == cli("detect", "--image", frame, "--camera", CAMERA, "--json").json()
    assert sorted(o.role for o in d.objects) == ["goal", "heading", "obstacle", "obstacle", "obstacle", "robot"]
    # Without a camera: pixels only, as detect without --camera.
    assert qt.vision.detect(image).to_dict() == cli("detect", "--image", frame, "--json").json()


def test_detect_reads_a_strided_view_and_rejects_a_wrong_shape(frame):
    image = qt.vision.read_image(str(frame))
    flipped = image[:, ::-1]  # not C-contiguous: converted, same objects mirrored
    assert len(qt.vision.detect(flipped).objects) == len(qt.vision.detect(image).objects)
    with pytest.raises(ValueError, match="key 'image'"):
        qt.vision.detect(image[:, :, 0])


def test_calibrate_camera_to_dict_is_what_the_cli_prints():
    c = qt.vision.calibrate_camera(BOARD, square=0.025)
    assert c.to_dict() == cli("calibrate", "camera", "--image", BOARD, "--square", 0.025,
                              "--json").json()
    # The same from the decoded array (no file).
    a = qt.vision.calibrate_camera(qt.vision.read_image(BOARD), square=0.025)
    np.testing.assert_allclose(a.camera.H_image_floor, c.camera.H_image_floor, rtol=1e-9)


def test_bad_camera_file_raises_value_error_with_the_cli_line(tmp_path):
    bad = tmp_path / "camera.yaml"
    bad.write_text("image_size: [640, 0]\nH_image_floor: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n")
    with pytest.raises(ValueError) as e:
        qt.vision.Camera.from_yaml(str(bad))
    assert str(e.value) == bad_input_line(cli("detect", "--image", BOARD, "--camera", bad))
