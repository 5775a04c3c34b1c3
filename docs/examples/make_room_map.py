"""Writes docs/examples/room-map.pgm and room-map.yaml: the occupancy map of room.toml, as a
robot's navigation stack would have it (ROS map_server / nav2 format, trinary, 5 cm cells).

Two rooms, 8 m x 6 m together, split by a wall at x = 3.0 to 3.1 m with a 1.2 m doorway
(y = 1.4 to 2.6 m); a table in each room, drawn as occupied; an unseen corner (unknown) in the
far room. The image's row 0 is its top (the map's largest y). Run from the repository root:

    python3 docs/examples/make_room_map.py
"""

import pathlib

HERE = pathlib.Path(__file__).resolve().parent
RES = 0.05
ORIGIN = (-1.0, -1.0)
W, H = 160, 120  # 8 m x 6 m

FREE, OCCUPIED, UNKNOWN = 254, 0, 205  # map_saver's shades


def box(x0, y0, x1, y1):
    return (x0, y0, x1, y1)


OCCUPIED_BOXES = [
    box(-1.0, -1.0, 7.0, -0.9),  # outer walls
    box(-1.0, 4.9, 7.0, 5.0),
    box(-1.0, -1.0, -0.9, 5.0),
    box(6.9, -1.0, 7.0, 5.0),
    box(3.0, -1.0, 3.1, 1.4),  # the dividing wall and its doorway, y 1.4 to 2.6
    box(3.0, 2.6, 3.1, 5.0),
    box(1.1, 3.2, 1.9, 3.8),  # left_table of room.toml
    box(5.1, 0.7, 5.9, 1.3),  # right_table
]
UNKNOWN_BOXES = [box(5.9, 3.9, 6.9, 4.9)]  # a corner the robot has not seen


def shade(x, y):
    for x0, y0, x1, y1 in OCCUPIED_BOXES:
        if x0 <= x < x1 and y0 <= y < y1:
            return OCCUPIED
    for x0, y0, x1, y1 in UNKNOWN_BOXES:
        if x0 <= x < x1 and y0 <= y < y1:
            return UNKNOWN
    return FREE


def main():
    pixels = bytearray()
    for row in range(H):  # row 0 at the top
        y = ORIGIN[1] + (H - 1 - row + 0.5) * RES
        for col in range(W):
            x = ORIGIN[0] + (col + 0.5) * RES
            pixels.append(shade(x, y))
    (HERE / "room-map.pgm").write_bytes(b"P5\n%d %d\n255\n" % (W, H) + bytes(pixels))
    (HERE / "room-map.yaml").write_text(
        "image: room-map.pgm\n"
        f"resolution: {RES}\n"
        f"origin: [{ORIGIN[0]}, {ORIGIN[1]}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n"
        "mode: trinary\n"
    )


if __name__ == "__main__":
    main()
