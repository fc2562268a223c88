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
image's alpha channel is averaged in too) and ``occ = shade`` if ``negate`` else
``1 - shade``. ``trinary``: ``occ > occupied_thresh`` is occupied (100), ``occ < free_thresh``
free (0), anything else unknown (-1). ``scale``: a pixel that is not fully opaque is unknown,
the thresholds as in ``trinary``, and between them ``rint(100 (occ - free) / (occupied -
free))``. ``raw``: ``round(255 shade)`` where that is 0-100, else unknown. The grid's row 0 is
the image's *bottom* row (the map's y grows upward), as Nav2 stores it.

Every problem of a map file is one :class:`MapError` line naming the file and the fix.
"""

from __future__ import annotations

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
    """A map file that cannot be read, in one line naming the file and the fix."""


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
    except yaml.YAMLError as error:
        raise MapError(f"{path}: not YAML ({str(error).splitlines()[0]})") from None
    settings = _settings(path, data)
    shade, alpha = _read_image(path, settings["image"])
    grid = _occupancy(shade, alpha, settings)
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
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MapError(f"{path}: {key}: expected a number, got {value!r}")
    return float(value)


def _read_image(path: Path, image: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """The image's shade (mean of its colour channels, 0-1, top row first) and its alpha (0-1,
    None without an alpha channel)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(image) as picture:
            if picture.mode.startswith("I"):  # 16-bit grey (PGM or PNG)
                return np.asarray(picture, dtype=np.float64) / 65535.0, None
            has_alpha = picture.mode in ("LA", "RGBA", "PA") or "transparency" in picture.info
            converted = picture.convert("RGBA" if has_alpha else "RGB")
            pixels = np.asarray(converted, dtype=np.float64) / 255.0
    except FileNotFoundError:
        raise MapError(f"{path}: image: no file {image}") from None
    except (OSError, UnidentifiedImageError) as error:
        raise MapError(f"{path}: image: cannot read {image} ({error})") from None
    return pixels[..., :3].mean(axis=-1), pixels[..., 3] if has_alpha else None


def _occupancy(shade: np.ndarray, alpha: np.ndarray | None, settings: dict[str, Any]) -> np.ndarray:
    """The int8 grid (top row first) of an image's shade and alpha, by the map's mode."""
    mode, free, occupied = settings["mode"], settings["free_thresh"], settings["occupied_thresh"]
    if mode == "trinary" and alpha is not None:  # Nav2 averages alpha in with the colours
        shade = (3 * shade + alpha) / 4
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
            grid[alpha < 1.0] = UNKNOWN
    return grid
