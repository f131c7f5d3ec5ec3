#!/usr/bin/env python3
"""Writes scenes/terrain/rough_ground.png: a 16-bit grayscale height map of rough ground.

Smooth random bumps (a sum of 40 two-dimensional cosines of wavelengths 0.4-3 m, seeded, so the
file is the same on every run), 161 x 161 samples; with the scene's resolution = 0.05 m it is an
8 m square, and white is `height_scale` metres. Python's standard library only.

    python3 scripts/rough_ground.py [OUT.png]
"""

import math
import random
import struct
import sys
import zlib

SIZE = 161
RESOLUTION = 0.05  # m per sample, as the scene reads it


def heights():
    rng = random.Random(20261222)
    waves = []
    for _ in range(40):
        wavelength = rng.uniform(0.4, 3.0)
        direction = rng.uniform(0.0, math.tau)
        k = math.tau / wavelength
        # Longer waves are taller: amplitude grows with the wavelength.
        waves.append((k * math.cos(direction), k * math.sin(direction),
                      rng.uniform(0.0, math.tau), wavelength))
    grid = []
    for i in range(SIZE):
        y = (SIZE // 2 - i) * RESOLUTION
        row = []
        for j in range(SIZE):
            x = (j - SIZE // 2) * RESOLUTION
            row.append(sum(a * math.cos(kx * x + ky * y + phase)
                           for kx, ky, phase, a in waves))
        grid.append(row)
    low = min(min(r) for r in grid)
    high = max(max(r) for r in grid)
    return [[(h - low) / (high - low) for h in r] for r in grid]


def write_png(path, grid):
    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    raw = b"".join(
        b"\x00" + b"".join(struct.pack(">H", round(h * 65535)) for h in row) for row in grid
    )
    header = struct.pack(">IIBBBBB", len(grid[0]), len(grid), 16, 0, 0, 0, 0)
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", header))
        f.write(chunk(b"IDAT", zlib.compress(raw, 9)))
        f.write(chunk(b"IEND", b""))


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "scenes/terrain/rough_ground.png"
    write_png(out, heights())
    print(f"wrote {out}")
