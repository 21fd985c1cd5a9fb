# SPDX-License-Identifier: BSD-3-Clause
"""A brute-force ray marcher over a City's prisms, independent of City.skymask: steps out along a
ray and takes the highest roof it finds above each step. Shared by the city and LEO tests."""
from __future__ import annotations

import math

import numpy as np
from matplotlib.path import Path as MplPath


def building_paths(city):
    """Each prism as (footprint path, bbox low, bbox high, top height) for march()."""
    out = []
    for p in city.prisms:
        verts, codes = [], []
        for ring in p.rings_enu_m:
            verts += list(ring) + [ring[0]]
            codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(ring) - 1) + [MplPath.CLOSEPOLY]
        allv = np.vstack(p.rings_enu_m)
        out.append((MplPath(np.array(verts), codes), allv.min(0), allv.max(0), p.top_m))
    return out


def nearest_base(city, x, y):
    """Ground height of the prism whose footprint edge is nearest (x, y)."""
    best, base = math.inf, None
    for p in city.prisms:
        for ring in p.rings_enu_m:
            d = np.roll(ring, -1, axis=0) - ring
            rel = np.array([x, y]) - ring
            t = np.clip((rel * d).sum(1) / (d * d).sum(1), 0.0, 1.0)
            dist = np.hypot(*(rel - t[:, None] * d).T).min()
            if dist < best:
                best, base = dist, p.base_m
    return base


def march(paths, x, y, z0, az_deg, ratio, r_max):
    """Max elevation along rays at az_deg: geometric steps r·ratio from 5 cm to r_max."""
    r = 0.05 * ratio ** np.arange(int(math.log(r_max / 0.05) / math.log(ratio)) + 2)
    az = np.radians(np.atleast_1d(az_deg))
    px = (x + np.outer(np.sin(az), r)).ravel()
    py = (y + np.outer(np.cos(az), r)).ravel()
    rr = np.tile(r, len(az))
    order = np.argsort(px)
    sx = px[order]
    el = np.zeros(px.size)
    for path, lo, hi, top in paths:
        i0, i1 = np.searchsorted(sx, [lo[0], hi[0]])
        cand = order[i0:i1]
        cand = cand[(py[cand] >= lo[1]) & (py[cand] <= hi[1])]
        if len(cand):
            hit = cand[path.contains_points(np.column_stack([px[cand], py[cand]]))]
            el[hit] = np.maximum(el[hit], np.degrees(np.arctan2(top - z0, rr[hit])))
    return el.reshape(len(az), -1).max(axis=1)
