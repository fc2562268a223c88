"""Occupancy-grid maps read as Nav2's map_io reads them: its own test map and expected grid,
every mode, negate, alpha, plain PGM, and one clear line for every bad map."""

from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from navbench.envs.mapworld.occupancy import FREE, OCCUPIED, UNKNOWN, MapError, load_map

NAV2 = Path(__file__).resolve().parents[2] / "data" / "nav2-testmap"
MAPS = Path(__file__).resolve().parents[3] / "navbench" / "data" / "maps"
EXPECTED = np.loadtxt(NAV2 / "expected_grid.csv", delimiter=",", comments="#", dtype=np.int8)
#: Nav2's test map has a yaw of 1 rad, which its test (and navbench) lays out unrotated
pytestmark = pytest.mark.filterwarnings("ignore:.*origin. a yaw of 1 rad is ignored:UserWarning")


def _map_file(folder, image, **keys):
    """A map YAML in ``folder`` naming ``image``, Nav2's usual thresholds unless given."""
    data = {"image": str(image), "resolution": 0.1, "origin": [0.0, 0.0, 0.0], "negate": 0}
    data |= {"occupied_thresh": 0.65, "free_thresh": 0.196} | keys
    path = folder / "map.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("image", ["testmap.pgm", "testmap.png", "testmap.bmp"])
def test_nav2s_test_map_loads_to_the_grid_nav2s_test_expects(tmp_path, image):
    settings = yaml.safe_load((NAV2 / "testmap.yaml").read_text())
    path = tmp_path / "testmap.yaml"
    path.write_text(yaml.safe_dump({**settings, "image": str(NAV2 / image)}))
    loaded = load_map(path)
    assert loaded.grid.dtype == np.int8 and loaded.grid.shape == (10, 10)
    np.testing.assert_array_equal(loaded.grid, EXPECTED)
    assert loaded.resolution == 0.1 and loaded.origin == (2.0, 3.0, 1.0)
    assert loaded.size_m == pytest.approx((1.0, 1.0))


def test_the_image_is_found_beside_its_yaml_and_a_plain_pgm_reads_as_the_binary_one(tmp_path):
    assert np.array_equal(load_map(NAV2 / "testmap.yaml").grid, EXPECTED)  # image: testmap.png
    grey = np.asarray(Image.open(NAV2 / "testmap.pgm"))
    rows = "\n".join(" ".join(str(v) for v in row) for row in grey)
    (tmp_path / "plain.pgm").write_text(f"P2\n# written by hand\n10 10\n255\n{rows}\n")
    settings = yaml.safe_load((NAV2 / "testmap.yaml").read_text())
    (tmp_path / "plain.yaml").write_text(yaml.safe_dump({**settings, "image": "plain.pgm"}))
    np.testing.assert_array_equal(load_map(tmp_path / "plain.yaml").grid, EXPECTED)


def test_each_mode_reads_a_row_of_greys_as_nav2_does(tmp_path):
    # greys 0, 100, 205, 254: occ = 1 - g / 255 = 1, 0.608, 0.196, 0.004
    Image.fromarray(np.array([[0, 100, 205, 254]], dtype=np.uint8)).save(tmp_path / "row.png")
    grid = {mode: load_map(_map_file(tmp_path, "row.png", mode=mode)).grid[0].tolist() for mode in
            ("trinary", "scale", "raw")}  # fmt: skip
    assert grid["trinary"] == [OCCUPIED, UNKNOWN, UNKNOWN, FREE]  # 0.196 is not < free_thresh
    assert grid["scale"] == [OCCUPIED, 91, 0, FREE]  # rint(100 (0.608 - 0.196) / 0.454)
    assert grid["raw"] == [0, 100, UNKNOWN, UNKNOWN]  # the grey itself where it is 0-100
    negated = load_map(_map_file(tmp_path, "row.png", negate=1)).grid[0].tolist()
    assert negated == [FREE, UNKNOWN, OCCUPIED, OCCUPIED]


def test_colour_is_averaged_and_alpha_counts_as_nav2_counts_it(tmp_path):
    red, clear_white, black, yellow = (
        [255, 0, 0, 255],
        [255] * 3 + [0],
        [0] * 3 + [255],
        [255, 255, 0, 255],
    )
    pixels = np.array([[red, clear_white, black, yellow]], dtype=np.uint8)
    Image.fromarray(pixels, "RGBA").save(tmp_path / "rgba.png")
    # trinary averages alpha in: shades (1 + 0 + 0 + 1) / 4 = 0.5, 0.75, 0.25, 0.75
    trinary = load_map(_map_file(tmp_path, "rgba.png")).grid[0].tolist()
    assert trinary == [UNKNOWN, UNKNOWN, OCCUPIED, UNKNOWN]
    # scale does not: occ 2/3, (not opaque), 1, 1/3 -> rint(100 (1/3 - 0.196) / 0.454) = 30
    scale = load_map(_map_file(tmp_path, "rgba.png", mode="scale")).grid[0].tolist()
    assert scale == [OCCUPIED, UNKNOWN, OCCUPIED, 30]


def test_row_0_is_the_images_bottom_row(tmp_path):
    picture = np.full((3, 2), 254, dtype=np.uint8)
    picture[0] = 0  # the image's top row: the map's last row
    Image.fromarray(picture).save(tmp_path / "top.pgm")
    grid = load_map(_map_file(tmp_path, "top.pgm")).grid
    assert grid[-1].tolist() == [OCCUPIED] * 2 and grid[:2].tolist() == [[FREE] * 2] * 2


def test_the_shipped_maps_load_with_free_space_and_unknown_outside():
    willow = load_map(MAPS / "willow" / "willow-full.yaml")
    assert willow.grid.shape == (526, 584) and willow.size_m == pytest.approx((58.4, 52.6))
    assert 0.3 < willow.free().mean() < 0.6 and (willow.grid == UNKNOWN).any()
    depot = load_map(MAPS / "depot" / "depot.yaml")
    assert depot.grid.shape == (307, 604) and depot.resolution == 0.05


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"image": "nothere.png"}, "image: no file"),
        ({"image": "junk.png"}, "image: cannot read"),
        ({"image": "garbled.pgm"}, "garbled.pgm (invalid literal"),  # once a raw int() error
        ({"resolution": 0}, "resolution: must be > 0"),
        ({"free_thresh": 0.7}, "need 0 <= free_thresh < occupied_thresh <= 1"),
        ({"origin": [0, 0]}, "origin: expected [x, y, yaw]"),
        ({"mode": "fancy"}, "mode: expected one of trinary, scale, raw"),
        ({"negate": 2}, "negate: expected 0 or 1"),
        ({"resolution": "fine"}, "resolution: expected a number"),
        ({"resolution": float("nan")}, "resolution: expected a finite number"),
        ({"origin": [0.0, float("inf"), 0.0]}, "origin: expected a finite number"),
        ({"image": "huge.pgm"}, "huge.pgm is too large to read (200000000 pixels; Pillow"),
        ({"image": "latin1.yaml"}, "not a map YAML file (not UTF-8 text)"),
    ],
)
def test_a_bad_map_is_one_line_naming_the_file_and_the_fix(tmp_path, change, needle):
    (tmp_path / "junk.png").write_bytes(b"not an image")
    (tmp_path / "garbled.pgm").write_bytes(b"P5 garbage\n")  # a PGM header Pillow cannot parse
    Image.fromarray(np.zeros((2, 2), dtype=np.uint8)).save(tmp_path / "ok.png")
    # a header past PIL's pixel limit (a decompression bomb to PIL; 200 M pixels)
    (tmp_path / "huge.pgm").write_bytes(b"P5\n20000 10000\n255\n" + bytes(64))
    path = _map_file(tmp_path, change.pop("image", "ok.png"), **change)
    if "latin1" in str(yaml.safe_load(path.read_text())["image"]):
        path.write_bytes("image: caf\xe9.png\n".encode("latin-1"))  # not UTF-8
    with pytest.raises(MapError) as refused:
        load_map(path)
    message = str(refused.value)
    assert message.startswith(f"{path}: ") and needle in message and "\n" not in message


def test_a_missing_key_or_file_is_named(tmp_path):
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump({"image": "a.png", "resolution": 0.1}))
    with pytest.raises(MapError, match=r"map.yaml: origin: missing \(a map file has image, "):
        load_map(path)
    with pytest.raises(MapError, match="cannot read the map file"):
        load_map(tmp_path / "absent.yaml")


def test_a_yaw_in_the_origin_loads_unrotated_and_says_so(tmp_path):
    Image.fromarray(np.full((4, 6), 254, dtype=np.uint8)).save(tmp_path / "m.png")
    with pytest.warns(UserWarning, match=r"origin: a yaw of 0.5 rad is ignored"):
        rotated = load_map(_map_file(tmp_path, "m.png", origin=[1.0, 2.0, 0.5]))
    assert rotated.grid.shape == (4, 6) and rotated.origin == (1.0, 2.0, 0.5)


def test_a_shade_equal_to_a_threshold_is_on_nav2s_side_of_it(tmp_path):
    """Nav2 sums a pixel's channels, then divides: grey 204 is a shade of exactly 204 / 255 =
    0.8, which is not > occupied_thresh 0.8 (unknown). The mean of three shades 0.8 rounded on
    their own is 0.8000000000000002, which was (occupied)."""
    Image.fromarray(np.array([[204, 51]], dtype=np.uint8)).save(tmp_path / "edge.pgm")
    trinary = load_map(_map_file(tmp_path, "edge.pgm", negate=1, occupied_thresh=0.8))
    assert trinary.grid[0].tolist() == [UNKNOWN, UNKNOWN]
    # scale: occ 51 / 255 = 0.2 exactly, rint(100 (0.2 - 0.1) / 0.8) = rint(12.5) = 12
    scale = load_map(_map_file(tmp_path, "edge.pgm", negate=1, mode="scale",
                              occupied_thresh=0.9, free_thresh=0.1))  # fmt: skip
    assert scale.grid[0].tolist() == [88, 12]  # rint(100 (0.8 - 0.1) / 0.8) = rint(87.5)


def test_a_transparent_pixel_of_a_16_bit_png_is_unknown(tmp_path):
    """A 16-bit grey PNG's tRNS colour is transparent: Nav2 averages its alpha in (trinary)
    or makes it unknown (scale); it was read as an opaque white, free space."""
    picture = np.array([[65535, 52428, 0]], dtype=np.uint16)
    Image.fromarray(picture).save(tmp_path / "grey16.png", transparency=65535)
    # trinary shades (3 + 0) / 4 = 0.75, (3 * 0.8 + 1) / 4 = 0.85, (0 + 1) / 4 = 0.25
    trinary = load_map(_map_file(tmp_path, "grey16.png")).grid[0].tolist()
    assert trinary == [UNKNOWN, FREE, OCCUPIED]
    scale = load_map(_map_file(tmp_path, "grey16.png", mode="scale")).grid[0].tolist()
    assert scale[0] == UNKNOWN and scale[2] == OCCUPIED
