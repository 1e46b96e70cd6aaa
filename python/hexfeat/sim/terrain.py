"""Terrain families and the locations drawn from them.

A *terrain family* (concrete, grass, mulch, rocks, free) is a distribution over contact
physics and ground shape; a *location* is one draw from it: one site with its own
friction, contact softness and roughness, as real sites of one class differ (a wet lawn
and a dry one, fine and coarse gravel). Everything the robot feels comes from the
contact physics: MuJoCo's soft-contact time constant and damping ratio (``solref``),
impedance curve (``solimp``), Coulomb friction, and a heightfield with smooth
unevenness, stones, chips or tufts.

Soft ground is modelled as compliant contact (a large ``solref`` time constant lets
the foot sink and the load build up slowly) plus low bumps that the soft contact
flattens. The classes differ where real ones do: concrete is hard, flat and grippy;
grass is soft, springy (under-damped) and grippy with small tufts; mulch is the
softest and dead (critically damped), slippery, and uniformly uneven, a carpet of many
small chips (finer or coarser by site); rocks are hard everywhere, a gritty bed with
larger, sparser stones of a size that varies by site (fine gravel to cobbles).
Families overlap at their edges on purpose (coarse mulch against fine gravel), which is
what makes leave-one-location-out harder than k-fold.

A location's ground is a fixed function of the position on its site (see
:func:`heightfield`), so that the runs at one location can walk different lines over the
same ground.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hexfeat.errors import InputError

__all__ = [
    "TERRAINS",
    "WALKING_TERRAINS",
    "LocationParams",
    "draw_location",
    "heightfield",
]

TERRAINS: tuple[str, ...] = ("concrete", "grass", "mulch", "rocks", "free")
WALKING_TERRAINS: tuple[str, ...] = ("concrete", "grass", "mulch", "rocks")


@dataclass(frozen=True)
class LocationParams:
    """One location: its class and the physical parameters drawn for it.

    Lengths in metres, densities per square metre, ``slope_deg`` the ground's pitch
    along the walking direction. ``solref`` is (time constant s, damping ratio),
    ``solimp`` is (dmin, dmax, width m) as in MuJoCo.
    """

    terrain: str
    location: str
    seed: int
    friction: float = 0.0
    solref: tuple[float, float] = (0.02, 1.0)
    solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    unevenness_m: float = 0.0
    unevenness_scale_m: float = 0.1
    bump_density_m2: float = 0.0
    bump_radius_m: tuple[float, float] = (0.01, 0.02)
    bump_height_m: tuple[float, float] = (0.0, 0.0)
    slope_deg: float = 0.0

    def to_meta(self) -> dict[str, Any]:
        """The parameters as a JSON-ready dict."""
        d = asdict(self)
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}


def _logu(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def draw_location(terrain: str, index: int, seed: int) -> LocationParams:
    """Draw location number ``index`` of family ``terrain`` (deterministic per seed)."""
    if terrain not in TERRAINS:
        raise InputError(f"terrain must be one of {TERRAINS}, got {terrain!r}")
    rng = np.random.default_rng([seed, TERRAINS.index(terrain), index])
    name = f"{terrain}-{index:02d}"
    geo_seed = int(rng.integers(0, 2**31 - 1))
    if terrain == "free":
        return LocationParams(terrain, name, geo_seed)
    if terrain == "concrete":
        # Hard, flat and grippy: stiff contact (the 2·timestep minimum is 4 ms).
        return LocationParams(
            terrain,
            name,
            geo_seed,
            friction=float(rng.uniform(0.75, 1.05)),
            solref=(float(rng.uniform(0.004, 0.006)), 1.0),
            solimp=(0.95, 0.99, 0.001),
            unevenness_m=float(rng.uniform(0.0005, 0.0015)),
            unevenness_scale_m=0.03,
            slope_deg=float(rng.uniform(-1.0, 1.0)),
        )
    if terrain == "grass":
        # Soft and springy (turf rebounds: damping ratio below 1), grippy, small tufts.
        return LocationParams(
            terrain,
            name,
            geo_seed,
            friction=float(rng.uniform(0.8, 1.2)),
            solref=(_logu(rng, 0.025, 0.045), float(rng.uniform(0.25, 0.5))),
            solimp=(float(rng.uniform(0.5, 0.7)), 0.95, float(rng.uniform(0.01, 0.02))),
            unevenness_m=float(rng.uniform(0.003, 0.008)),
            unevenness_scale_m=float(rng.uniform(0.1, 0.3)),
            bump_density_m2=float(rng.uniform(100.0, 250.0)),
            bump_radius_m=(0.015, 0.03),
            bump_height_m=(0.003, float(rng.uniform(0.006, 0.012))),
            slope_deg=float(rng.uniform(-1.5, 1.5)),
        )
    if terrain == "mulch":
        # Wood chips: a soft, dead layer (critically damped: the chips absorb the impact
        # and the foot sinks in), slippery, and uniformly uneven: a carpet of many small
        # chips on a lumpy bed, so that every footfall meets much the same ground. Sites
        # differ in coarseness: fine chips near the grass end, coarse bark nuggets on a
        # lumpier bed towards fine gravel.
        coarse = float(rng.uniform(0.0, 1.0))
        return LocationParams(
            terrain,
            name,
            geo_seed,
            friction=float(rng.uniform(0.45, 0.7)),
            solref=(_logu(rng, 0.025, 0.045), float(rng.uniform(0.95, 1.2))),
            solimp=(float(rng.uniform(0.4, 0.6)), 0.95, float(rng.uniform(0.015, 0.03))),
            unevenness_m=0.002 + 0.006 * coarse,
            unevenness_scale_m=float(rng.uniform(0.02, 0.05)),
            bump_density_m2=1000.0 - 500.0 * coarse,
            bump_radius_m=(0.012, 0.016 + 0.014 * coarse),
            bump_height_m=(0.003, 0.006 + 0.01 * coarse),
            slope_deg=float(rng.uniform(-1.5, 1.5)),
        )
    # rocks: hard stones, larger and sparser than chips (stone size varies by site, from
    # fine gravel to cobbles), on a hard, gritty bed that the foot meets between them.
    r_hi = float(rng.uniform(0.05, 0.1))
    return LocationParams(
        terrain,
        name,
        geo_seed,
        friction=float(rng.uniform(0.5, 0.85)),
        solref=(_logu(rng, 0.004, 0.008), float(rng.uniform(0.8, 1.1))),
        solimp=(0.9, 0.99, float(rng.uniform(0.001, 0.002))),
        unevenness_m=float(rng.uniform(0.003, 0.005)),
        unevenness_scale_m=0.03,
        bump_density_m2=float(rng.uniform(30.0, 55.0)),
        bump_radius_m=(0.04, r_hi),
        bump_height_m=(0.015, 0.55 * r_hi),
        slope_deg=float(rng.uniform(-1.0, 1.0)),
    )


#: Number of random-phase plane waves of a site's smooth unevenness.
_MODES = 256
#: Side of the square tiles in which a site's bumps are drawn, metres.
_TILE_M = 1.0


def _site_rng(site_seed: int, *key: int) -> np.random.Generator:
    # SeedSequence entropy must be non-negative: shift tile indices into range.
    return np.random.default_rng([site_seed, *(k + 2**31 for k in key)])


def heightfield(
    params: LocationParams,
    length_m: float,
    width_m: float,
    spacing_m: float = 0.01,
    seed: int | None = None,
    *,
    origin_m: tuple[float, float] = (0.0, 0.0),
    heading_rad: float = 0.0,
) -> npt.NDArray[np.float64]:
    """Ground heights (nrow, ncol) in metres for a patch of ``params``'s location.

    A location is one unbounded site: its ground is a fixed function of the position
    on the site, set by ``params.seed`` (or ``seed``). The patch is the rectangle of
    that site that starts at ``origin_m`` (site coordinates, m) and runs ``length_m``
    along the direction ``heading_rad`` (from the site's x axis), ``width_m`` across
    it, centred on that line. Row = y across the patch from -width/2 to +width/2,
    column = x along it, ``spacing_m`` apart. Two patches that overlap on the site
    have the same ground where they overlap (up to the constant shift below).

    The ground is the sum of the slope (``slope_deg`` along the site's x axis), the
    smooth unevenness (a Gaussian random field of standard deviation
    ``unevenness_m`` and correlation length ``unevenness_scale_m``, as a sum of
    random-phase plane waves) and the bumps (stones, chips, tufts: spherical caps,
    a Poisson process of ``bump_density_m2`` drawn per 1 m tile of the site), then
    shifted so the lowest point of the patch is 0.
    """
    site_seed = params.seed if seed is None else seed
    ncol = max(2, round(length_m / spacing_m) + 1)
    nrow = max(2, round(width_m / spacing_m) + 1)
    x = np.linspace(0.0, length_m, ncol)
    y = np.linspace(-width_m / 2.0, width_m / 2.0, nrow)
    ox, oy = float(origin_m[0]), float(origin_m[1])
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    # Site coordinates of the grid: p = origin + R(heading) q, q = (x, y) on the patch.
    site_x = ox + c * x[None, :] - s * y[:, None]
    h = math.tan(math.radians(params.slope_deg)) * site_x
    if params.unevenness_m > 0.0:
        # Smoothing white noise with a Gaussian of width sigma gives the covariance
        # exp(-r^2 / (4 sigma^2)), whose spectrum is a Gaussian of per-axis standard
        # deviation 1 / (sigma sqrt 2): draw the waves' wave vectors from it.
        sigma = max(params.unevenness_scale_m, 0.5 * spacing_m)
        rng = _site_rng(site_seed, 1)
        k = rng.normal(0.0, 1.0 / (sigma * math.sqrt(2.0)), (_MODES, 2))
        phase = rng.uniform(0.0, 2.0 * math.pi, _MODES)
        # k . p = k . origin + (R^T k) . q: separable in the patch's x and y.
        kx = c * k[:, 0] + s * k[:, 1]
        ky = -s * k[:, 0] + c * k[:, 1]
        lead = np.exp(1j * (k[:, 0] * ox + k[:, 1] * oy + phase))
        across = np.exp(1j * np.outer(y, ky)) * lead
        along = np.exp(1j * np.outer(x, kx))
        waves = (across @ along.T).real * math.sqrt(2.0 / _MODES)
        h += params.unevenness_m * waves
    if params.bump_density_m2 > 0.0 and params.bump_height_m[1] > 0.0:
        h += _bumps(params, site_seed, x, y, (ox, oy), (c, s), spacing_m)
    h -= h.min()
    return np.asarray(h, dtype=np.float64)


def _bumps(
    params: LocationParams,
    site_seed: int,
    x: npt.NDArray[np.float64],
    y: npt.NDArray[np.float64],
    origin: tuple[float, float],
    rot: tuple[float, float],
    spacing_m: float,
) -> npt.NDArray[np.float64]:
    """The bumps of the site that reach the patch, as heights on the patch grid."""
    r_lo, r_hi = params.bump_radius_m
    z_lo, z_hi = params.bump_height_m
    ox, oy = origin
    c, s = rot
    length_m, half_w = float(x[-1]), float(y[-1])
    corners = [
        (qx, qy) for qx in (-r_hi, length_m + r_hi) for qy in (-half_w - r_hi, half_w + r_hi)
    ]
    px = [ox + c * qx - s * qy for qx, qy in corners]
    py = [oy + s * qx + c * qy for qx, qy in corners]
    centres: list[npt.NDArray[np.float64]] = []
    for i in range(math.floor(min(px) / _TILE_M), math.floor(max(px) / _TILE_M) + 1):
        for j in range(math.floor(min(py) / _TILE_M), math.floor(max(py) / _TILE_M) + 1):
            rng = _site_rng(site_seed, 2, i, j)
            count = int(rng.poisson(params.bump_density_m2 * _TILE_M * _TILE_M))
            tile = np.empty((count, 4))
            tile[:, 0] = (i + rng.random(count)) * _TILE_M
            tile[:, 1] = (j + rng.random(count)) * _TILE_M
            tile[:, 2] = rng.uniform(r_lo, r_hi, count)
            tile[:, 3] = rng.uniform(z_lo, z_hi, count)
            centres.append(tile)
    b = np.concatenate(centres) if centres else np.empty((0, 4))
    # Into patch coordinates, q = R^T (p - origin); keep the bumps that reach the patch.
    dx, dy = b[:, 0] - ox, b[:, 1] - oy
    qx = c * dx + s * dy
    qy = -s * dx + c * dy
    keep = (qx > -b[:, 2]) & (qx < length_m + b[:, 2]) & (np.abs(qy) < half_w + b[:, 2])
    nrow, ncol = y.size, x.size
    bumps = np.zeros((nrow, ncol), dtype=np.float64)
    for cx_m, cy_m, r_m, top in zip(
        qx[keep], qy[keep] + half_w, b[keep, 2], b[keep, 3], strict=True
    ):
        cx, cy, r = cx_m / spacing_m, cy_m / spacing_m, r_m / spacing_m
        x0, x1 = int(max(0, cx - r)), int(min(ncol, max(0.0, cx + r + 2)))
        y0, y1 = int(max(0, cy - r)), int(min(nrow, max(0.0, cy + r + 2)))
        if x1 <= x0 or y1 <= y0:
            continue
        yy, xx = np.mgrid[y0:y1, x0:x1]
        q = 1.0 - ((xx - cx) ** 2 + (yy - cy) ** 2) / (r * r)
        cap = top * np.sqrt(np.clip(q, 0.0, None))
        np.maximum(bumps[y0:y1, x0:x1], cap, out=bumps[y0:y1, x0:x1])
    return bumps
