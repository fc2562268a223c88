"""Occupancy-grid maps in the ROS ``map_server`` format, read as Nav2's ``map_io`` reads them.

A map is a YAML file naming an image (PGM binary or plain, PNG or BMP; grey or colour, with or
without alpha) and saying how to read it:

- ``image``: the image's path, relative to the YAML file unless absolute;
- ``resolution``: metres per pixel (> 0);
- ``origin``: ``[x, y, yaw]``, the pose of the image's lower-left pixel in the map frame (m, m,
  rad; the grid is not rotated by ``yaw``, as in Nav2);
- ``negate``: 0 / 1 (or a boolean): whether white means occupied;
- ``occupied_thresh``, ``free_thresh``: thresholds on the occupancy ``occ`` of a pixel, with
  ``0 <= free_thresh < occupied_thresh <= 1``;
- ``mode`` (optional): ``trinary`` (the default), ``scale`` or ``raw``.

Per pixel, the *shade* is the mean of its colour channels in [0, 1] (in ``trinary`` mode an
image's alpha channel is averaged in too; the channels' values are summed and divided as Nav2
does, so a shade equal to a threshold stays on Nav2's side of it) and ``occ = shade`` if
``negate`` else ``1 - shade``. ``trinary``: ``occ > occupied_thresh`` is occupied (100), ``occ
< free_thresh`` free (0), anything else unknown (-1). ``scale``: a pixel that is not fully
opaque is unknown, the thresholds as in ``trinary``, and between them ``rint(100 (occ - free) /
(occupied - free))``. ``raw``: ``round(255 shade)`` where that is 0-100, else unknown. The
grid's row 0 is the image's *bottom* row (the map's y grows upward), as Nav2 stores it.

Every problem of a map file is one :class:`MapError` line naming the file and the fix.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

#: Cell values, as ``nav_msgs/OccupancyGrid`` has them.
FREE, OCCUPIED, UNKNOWN = 0, 100, -1
MODES = ("trinary", "scale", "raw")
#: The keys a map's YAML must have (``mode`` may be left out).
REQUIRED_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh")


class MapError(ValueError):
    """A map file that cannot be read, in one line naming the file and the fix; ``field`` is
    the world parameter that named the file."""

    field = "map"


class StationsError(MapError):
    """A stations file that cannot be used, in one line naming the file and the fix."""

    field = "stations"


@dataclass(frozen=True)
class OccupancyMap:
    """A loaded map: ``grid[row, col]`` (int8: 0 free, 100 occupied, -1 unknown, values in
    between in ``scale`` / ``raw`` mode; row 0 at the bottom), ``resolution`` (m per cell),
    ``origin`` (x m, y m, yaw rad of cell (0, 0)'s outer corner) and the YAML file read."""

    grid: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    source: Path

    @property
    def size_m(self) -> tuple[float, float]:
        """The map's width and height (m)."""
        rows, cols = self.grid.shape
        return cols * self.resolution, rows * self.resolution

    def free(self) -> np.ndarray:
        """Which cells are free (bool, the grid's shape): unknown space is not drivable."""
        return self.grid == FREE

    def fingerprint(self) -> str:
        """12 hex digits of a hash of what the robot meets: the grid's cells and shape, the
        resolution and the origin (not the file's name or place: a copy is the same map)."""
        digest = hashlib.sha256(np.ascontiguousarray(self.grid).tobytes())
        digest.update(repr((self.grid.shape, self.resolution, tuple(self.origin))).encode())
        return digest.hexdigest()[:12]


def load_map(path: str | Path) -> OccupancyMap:
    """The map described by the YAML file at ``path`` (see the module docstring); raises
    :class:`MapError` for a missing or unreadable file or image, a missing or malformed key,
    a resolution <= 0 or thresholds out of order."""
    import yaml

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise MapError(f"{path}: cannot read the map file ({error.strerror})") from None
    except UnicodeDecodeError:
        raise MapError(f"{path}: not a map YAML file (not UTF-8 text)") from None
    except yaml.YAMLError as error:
        raise MapError(f"{path}: not YAML ({str(error).splitlines()[0]})") from None
    settings = _settings(path, data)
    grid = _occupancy(_read_image(path, settings["image"]), settings)
    return OccupancyMap(np.flipud(grid).copy(), settings["resolution"], settings["origin"], path)


def _settings(path: Path, data: Any) -> dict[str, Any]:
    """The YAML's keys checked and converted; :class:`MapError` naming the first bad one."""
    if not isinstance(data, Mapping):
        raise MapError(f"{path}: expected a mapping of map keys ({', '.join(REQUIRED_KEYS)})")
    missing = [key for key in REQUIRED_KEYS if key not in data]
    if missing:
        raise MapError(f"{path}: {missing[0]}: missing (a map file has {', '.join(REQUIRED_KEYS)})")
    image = data["image"]
    if not isinstance(image, str) or not image:
        raise MapError(f"{path}: image: expected the image's file name, got {image!r}")
    out: dict[str, Any] = {"image": path.parent / image}
    for key in ("resolution", "occupied_thresh", "free_thresh"):
        out[key] = _number(path, key, data[key])
    if out["resolution"] <= 0:
        raise MapError(
            f"{path}: resolution: must be > 0 (metres per pixel), got {data['resolution']}"
        )
    if not 0 <= out["free_thresh"] < out["occupied_thresh"] <= 1:
        raise MapError(
            f"{path}: free_thresh {data['free_thresh']}, occupied_thresh "
            f"{data['occupied_thresh']}: need 0 <= free_thresh < occupied_thresh <= 1"
        )
    origin = data["origin"]
    if not isinstance(origin, (list, tuple)) or len(origin) != 3:
        raise MapError(f"{path}: origin: expected [x, y, yaw], got {origin!r}")
    out["origin"] = tuple(_number(path, "origin", value) for value in origin)
    if out["origin"][2] != 0:
        warnings.warn(
            f"{path}: origin: a yaw of {out['origin'][2]:g} rad is ignored (as Nav2's costmaps "
            "ignore it): the grid is laid out unrotated in the map frame",
            stacklevel=4,
        )
    negate = data["negate"]
    if negate not in (0, 1) or isinstance(negate, float):
        raise MapError(f"{path}: negate: expected 0 or 1, got {negate!r}")
    out["negate"] = bool(negate)
    mode = str(data.get("mode", "trinary")).lower()
    if mode not in MODES:
        raise MapError(f"{path}: mode: expected one of {', '.join(MODES)}, got {data['mode']!r}")
    out["mode"] = mode
    return out


def _number(path: Path, key: str, value: Any) -> float:
    """``value`` as a float; :class:`MapError` naming ``key`` unless it is a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MapError(f"{path}: {key}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise MapError(f"{path}: {key}: expected a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class _Pixels:
    """An image's pixels as Nav2 reads them (top row first): ``colour``, the sum of each
    pixel's red, green and blue values (a grey pixel's value three times), ``alpha`` (None
    without an alpha channel or a transparent colour), both in units of which ``top`` is full
    intensity (255, or 65535 for a 16-bit image)."""

    colour: np.ndarray
    alpha: np.ndarray | None
    top: float


def _read_image(path: Path, image: Path) -> _Pixels:
    """The image's pixels; :class:`MapError` for a missing, unreadable or too large image."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(image) as picture:
            if picture.mode.startswith("I"):  # 16-bit grey (PGM or PNG)
                return _grey16(picture)
            has_alpha = picture.mode in ("LA", "RGBA", "PA") or "transparency" in picture.info
            converted = picture.convert("RGBA" if has_alpha else "RGB")
            pixels = np.asarray(converted, dtype=np.float64)
    except FileNotFoundError:
        raise MapError(f"{path}: image: no file {image}") from None
    except Image.DecompressionBombError as error:  # its text: "Image size (N pixels) exceeds ..."
        size = str(error).split(")")[0].removeprefix("Image size (")
        raise MapError(
            f"{path}: image: {image} is too large to read ({size}; Pillow reads at most "
            f"{2 * Image.MAX_IMAGE_PIXELS} pixels); crop it or lower its resolution"
        ) from None
    except (OSError, UnidentifiedImageError, ValueError) as error:  # Pillow's header parse
        raise MapError(f"{path}: image: cannot read {image} ({error})") from None
    alpha = pixels[..., 3] if has_alpha else None
    return _Pixels(pixels[..., :3].sum(axis=-1), alpha, 255.0)


def _grey16(picture: Any) -> _Pixels:
    """A 16-bit grey image's pixels, its transparent value (a PNG's ``tRNS``) as alpha 0."""
    values = np.asarray(picture, dtype=np.float64)
    transparent = picture.info.get("transparency")
    alpha = None
    if isinstance(transparent, int):
        alpha = np.where(values == transparent, 0.0, 65535.0)
    return _Pixels(3.0 * values, alpha, 65535.0)


def _occupancy(pixels: _Pixels, settings: dict[str, Any]) -> np.ndarray:
    """The int8 grid (top row first) of an image's pixels, by the map's mode. The shade is
    Nav2's: the channels' values summed, divided by their count, then by full intensity (a
    mean of shades each rounded on its own put some pixels on the other side of a threshold
    that equals them)."""
    mode, free, occupied = settings["mode"], settings["free_thresh"], settings["occupied_thresh"]
    alpha, top = pixels.alpha, pixels.top
    if mode == "trinary" and alpha is not None:  # Nav2 averages alpha in with the colours
        shade = (pixels.colour + alpha) / 4.0 / top
    else:
        shade = pixels.colour / 3.0 / top
    occ = shade if settings["negate"] else 1.0 - shade
    grid = np.full(shade.shape, UNKNOWN, dtype=np.int8)
    if mode == "raw":
        percent = np.floor(shade * 255 + 0.5)  # round half away from zero, as std::round
        inside = (percent >= FREE) & (percent <= OCCUPIED)
        grid[inside] = percent[inside].astype(np.int8)
        return grid
    grid[occ < free] = FREE
    grid[occ > occupied] = OCCUPIED
    if mode == "scale":
        between = (occ >= free) & (occ <= occupied)
        grid[between] = np.rint((occ[between] - free) / (occupied - free) * 100.0).astype(np.int8)
        if alpha is not None:
            grid[alpha < top] = UNKNOWN
    return grid
