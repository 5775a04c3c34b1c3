"""Writes docs/examples/table.stl: the table of mesh-table.toml as a CAD export would give it, a
binary STL in millimetres (the scene scales it by 0.001) with its frame on the floor under the
top's centre: a 1200 mm x 700 mm top 40 mm thick at 720 mm on four 50 mm square legs, each part a
closed box of its own. Run from the repository root:

    python3 docs/examples/make_table_mesh.py
"""

import pathlib
import struct

HERE = pathlib.Path(__file__).resolve().parent

PARTS = [((-600, -350, 720), (600, 350, 760))] + [
    ((x - 25, y - 25, 0), (x + 25, y + 25, 720)) for x in (-550, 550) for y in (-300, 300)
]

# The 12 triangles of a box, outward, by corner index (bit 0: x, bit 1: y, bit 2: z high).
FACES = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4),
         (2, 6, 7), (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]


def triangles():
    for lo, hi in PARTS:
        corner = lambda i: [hi[k] if i >> k & 1 else lo[k] for k in range(3)]
        for f in FACES:
            yield [corner(i) for i in f]


def main():
    tris = list(triangles())
    data = b"graspmap docs/examples/table.stl".ljust(80, b" ") + struct.pack("<I", len(tris))
    for t in tris:
        data += struct.pack("<3f", 0.0, 0.0, 0.0)
        data += b"".join(struct.pack("<3f", *v) for v in t) + b"\0\0"
    (HERE / "table.stl").write_bytes(data)


if __name__ == "__main__":
    main()
