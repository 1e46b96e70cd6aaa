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
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.ndimage import gaussian_filter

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
        raise ValueError(f"terrain must be one of {TERRAINS}, got {terrain!r}")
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


def heightfield(
    params: LocationParams,
    length_m: float,
    width_m: float,
    spacing_m: float = 0.01,
    seed: int | None = None,
) -> npt.NDArray[np.float64]:
    """Ground heights (nrow, ncol) in metres for a patch of ``params``'s location.

    Row = y across the patch, column = x along it, ``spacing_m`` apart; the slope,
    the smooth unevenness and the bumps (stones, chips, tufts: spherical caps) are
    summed, then shifted so the lowest point is 0.
    """
    rng = np.random.default_rng(params.seed if seed is None else seed)
    ncol = max(2, round(length_m / spacing_m) + 1)
    nrow = max(2, round(width_m / spacing_m) + 1)
    x = np.linspace(0.0, length_m, ncol)
    h = np.zeros((nrow, ncol), dtype=np.float64)
    h += math.tan(math.radians(params.slope_deg)) * x[None, :]
    if params.unevenness_m > 0.0:
        noise = rng.standard_normal((nrow, ncol))
        sigma = max(params.unevenness_scale_m / spacing_m, 0.5)
        smooth = gaussian_filter(noise, sigma=sigma, mode="wrap")
        std = float(smooth.std())
        if std > 0.0:
            h += smooth * (params.unevenness_m / std)
    if params.bump_density_m2 > 0.0 and params.bump_height_m[1] > 0.0:
        count = int(rng.poisson(params.bump_density_m2 * length_m * width_m))
        bumps = np.zeros_like(h)
        r_lo, r_hi = params.bump_radius_m
        z_lo, z_hi = params.bump_height_m
        for _ in range(count):
            cx = rng.uniform(0, ncol - 1)
            cy = rng.uniform(0, nrow - 1)
            r = rng.uniform(r_lo, r_hi) / spacing_m
            top = rng.uniform(z_lo, z_hi)
            x0, x1 = int(max(0, cx - r)), int(min(ncol, cx + r + 2))
            y0, y1 = int(max(0, cy - r)), int(min(nrow, cy + r + 2))
            yy, xx = np.mgrid[y0:y1, x0:x1]
            q = 1.0 - ((xx - cx) ** 2 + (yy - cy) ** 2) / (r * r)
            cap = top * np.sqrt(np.clip(q, 0.0, None))
            np.maximum(bumps[y0:y1, x0:x1], cap, out=bumps[y0:y1, x0:x1])
        h += bumps
    h -= h.min()
    return h
