# SPDX-License-Identifier: BSD-3-Clause
"""The EGM96 geoid heights behind NMEA's altitude above mean sea level, against NGA's published
EGM96 test values and against u-blox receivers' own geoid separation (NAV-PVT height − hMSL)."""
from __future__ import annotations

import gzip
import io
import math

import pytest
from pyubx2 import UBX_PROTOCOL, UBXReader

from conftest import SHARED_UBX
from skyvis.geoid import undulation_m

#: NGA's EGM96 test points (the F477 program's README: lat, lon east [deg], N [m]).
NGA_EGM96 = [(38.6281550, 269.7791550, -31.628), (-14.6212170, 305.0211140, -2.969),
             (46.8743190, 102.4487290, -43.575), (-23.6174460, 133.8747120, 15.871),
             (38.6254730, 359.9995000, 50.066), (-0.4667440, 0.0023000, 17.329)]


@pytest.mark.parametrize("lat, lon, n", NGA_EGM96)
def test_the_grid_gives_nga_egm96_test_values(lat, lon, n):
    assert undulation_m(lat, lon) == pytest.approx(n, abs=0.5)  # measured: within 0.44 m
    assert undulation_m(lat, lon - 360.0) == pytest.approx(undulation_m(lat, lon), abs=1e-9)  # longitude wraps


@pytest.mark.parametrize("log", ["mixed_nav_39s.ubx", "spg510_glonass_navsat_300s.ubx", "zed_f9p_sfrbx_navpvt_19s.ubx"])
def test_the_receivers_own_geoid_separation_agrees(log):
    """Manchester, Moscow, Oregon. u-blox firmware carries a coarser geoid model than EGM96:
    the receivers' separations differ from EGM96 by 1.0–2.9 m at these three places."""
    path = SHARED_UBX / log
    if not path.exists():
        pytest.skip("../shared/data absent")
    data = gzip.decompress(path.read_bytes()) if log.endswith(".gz") else path.read_bytes()
    pvts = [p for _r, p in UBXReader(io.BytesIO(data), protfilter=UBX_PROTOCOL, quitonerror=0)
            if p is not None and p.identity == "NAV-PVT" and p.fixType >= 3]
    assert pvts
    p = pvts[0]
    receiver = (p.height - p.hMSL) / 1000.0
    assert abs(receiver) > 10.0  # a real separation, not a receiver writing 0
    assert undulation_m(p.lat, p.lon) == pytest.approx(receiver, abs=3.5)


def test_poles_and_bad_positions():
    assert undulation_m(90.0, 0.0) == pytest.approx(undulation_m(90.0, 123.0), abs=0.01)  # one value at a pole
    assert -107.0 < undulation_m(-90.0, 0.0) < 85.0
    for lat, lon in ((90.5, 0.0), (math.nan, 0.0), (0.0, math.inf)):
        with pytest.raises(ValueError):
            undulation_m(lat, lon)
    with pytest.raises(TypeError, match="numbers"):
        undulation_m("53", 0.0)  # as skyvis.skymask refuses text for angles


@pytest.mark.parametrize("lat", [-60.3, -0.5, 35.66, 72.9, 89.6])
def test_the_grid_is_continuous_across_the_antimeridian(lat):
    # The grid's last column wraps to its first: a step there would read another row.
    west, east = undulation_m(lat, 179.999), undulation_m(lat, -179.999)
    assert abs(west - east) < 0.05
    assert abs(undulation_m(lat, 179.5) - (undulation_m(lat, 179.0) + undulation_m(lat, 180.0)) / 2) < 1.0
