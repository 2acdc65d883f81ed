#!/usr/bin/python3
"""Initial particle positions of the bubbling-bed benchmark (DPMFoam side).

9,240 spheres of d = 1.2 mm on a simple cubic lattice of spacing 1.25 mm in the lower part
of the box 43.2 mm (x, width) x 124.8 mm (y, height) x 10 mm (z, thickness).

  per layer: 34 along x (34 * 1.25 = 42.5 mm <= 43.2 mm) x 8 along z (8 * 1.25 = 10 mm)
             = 272 particles
  layers:    ceil(9240 / 272) = 34; 33 full layers (8,976) + 264 in the top layer
  x centres: 0.975 + 1.25 i mm, i = 0..33 (centred: 0.375 mm gap to each side wall)
  z centres: 0.625 + 1.25 k mm, k = 0..7  (0.025 mm gap to the front and back walls)
  y centres: 0.625 + 1.25 j mm, j = 0..33 (0.025 mm gap to the floor; 0.05 mm between
             neighbours); top of the top layer at 41.875 + 0.6 = 42.475 mm
  order:     j (layer) slowest, then i (x), then k (z) fastest, so the 8 missing particles
             of the top layer are its last x column (x = 42.225 mm, all 8 z)

No jitter: the positions are exact and reproducible. Writes
  --csv FILE       x,y,z in metres, one particle a line, header "x,y,z" (height = y)
  --openfoam FILE  an OpenFOAM vectorField (constant/kinematicCloudPositions)
and prints a one-line summary.
"""
import argparse
import math

N = 9240
D = 1.2e-3
SPACING = 1.25e-3
WIDTH, HEIGHT, THICK = 43.2e-3, 124.8e-3, 10.0e-3


def lattice(n=N, spacing=SPACING):
    nx = int(math.floor(WIDTH / spacing + 1e-9))
    nz = int(math.floor(THICK / spacing + 1e-9))
    x0 = 0.5 * (WIDTH - (nx - 1) * spacing)
    z0 = 0.5 * (THICK - (nz - 1) * spacing)
    y0 = 0.5 * spacing
    per_layer = nx * nz
    layers = -(-n // per_layer)
    pts = []
    for j in range(layers):
        for i in range(nx):
            for k in range(nz):
                if len(pts) == n:
                    return pts, (nx, nz, layers)
                pts.append((x0 + i * spacing, y0 + j * spacing, z0 + k * spacing))
    return pts, (nx, nz, layers)


def check(pts):
    r = 0.5 * D
    for (x, y, z) in pts:
        assert r <= x <= WIDTH - r and r <= y <= HEIGHT - r and r <= z <= THICK - r, (x, y, z)
    assert len(set((round(x * 1e7), round(y * 1e7), round(z * 1e7)) for x, y, z in pts)) == len(pts)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--csv")
    ap.add_argument("--openfoam")
    a = ap.parse_args()
    pts, (nx, nz, layers) = lattice()
    check(pts)
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("x,y,z\n")
            for p in pts:
                f.write("%.7f,%.7f,%.7f\n" % p)
    if a.openfoam:
        with open(a.openfoam, "w") as f:
            f.write("FoamFile\n{\n    version 2.0;\n    format ascii;\n    class vectorField;\n"
                    "    object kinematicCloudPositions;\n}\n\n%d\n(\n" % len(pts))
            for p in pts:
                f.write("(%.7f %.7f %.7f)\n" % p)
            f.write(")\n")
    ymax = max(p[1] for p in pts) + 0.5 * D
    print("particles=%d per_layer=%dx%d=%d layers=%d top_of_bed=%.4f m solid_fraction=%.4f"
          % (len(pts), nx, nz, nx * nz, layers, ymax, math.pi / 6 * (D / SPACING) ** 3))


if __name__ == "__main__":
    main()
