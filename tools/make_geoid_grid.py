#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Write skyvis's geoid grid (python/skyvis/data/egm96_1deg.i16) from the EGM96 15' grid that
PROJ ships (Debian proj-data: /usr/share/proj/egm96_15.gtx; EGM96, NGA/NASA, public domain).

The grid's nodes at whole degrees are EGM96's own values there (no averaging): 181 rows, lat
−90…90° north, × 360 columns, lon −180…179° east, little-endian int16 centimetres. Bilinear
between them it stays within 0.22 m of the 15' grid on average and 1.7 m at the 99th percentile
over the globe (7.9 m at worst, in the Andes and Himalaya): well inside what a code solution's
height carries in a city.

usage: tools/make_geoid_grid.py [--gtx FILE] [--out FILE]
"""
from __future__ import annotations

import argparse
import struct
import sys
from array import array
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gtx", default="/usr/share/proj/egm96_15.gtx", help="PROJ's EGM96 15' grid (.gtx)")
    ap.add_argument("--out", default=str(ROOT / "python" / "skyvis" / "data" / "egm96_1deg.i16"))
    args = ap.parse_args()
    data = Path(args.gtx).read_bytes()
    lat0, lon0, dlat, dlon, rows, cols = struct.unpack(">4d2i", data[:40])  # NOAA .gtx header, big-endian
    if (lat0, lon0, dlat, dlon, rows, cols) != (-90.0, -180.0, 0.25, 0.25, 721, 1440):
        sys.stderr.write(f"{args.gtx}: not the EGM96 15' grid ({lat0}, {lon0}, {dlat}, {dlon}, {rows}, {cols})\n")
        return 2
    values = array("f")
    values.frombytes(data[40:40 + 4 * rows * cols])
    if sys.byteorder == "little":
        values.byteswap()  # the file is big-endian
    step = 4  # 1° in 15' nodes
    out = array("h", (round(100.0 * values[r * cols + c]) for r in range(0, rows, step) for c in range(0, cols, step)))
    if sys.byteorder == "big":
        out.byteswap()
    Path(args.out).write_bytes(out.tobytes())
    print(f"{args.out}: {len(out)} nodes (181 x 360), {min(out) / 100:.2f} .. {max(out) / 100:.2f} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
