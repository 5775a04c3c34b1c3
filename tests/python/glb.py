"""A glTF 2.0 binary reader written from the specification (Khronos glTF 2.0, "GLB File Format
Specification" and "Transformations"), independent of the Rust crate that writes the files:
the nodes' world matrices and the data of their accessors."""

import json
import struct

import numpy as np

COMPONENT = {5121: ("B", 1), 5125: ("I", 4), 5126: ("f", 4)}
WIDTH = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}


def _quat_matrix(x, y, z, w):
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def local_matrix(node):
    """A node's local transform: `matrix` (column-major), else T · R · S."""
    if "matrix" in node:
        return np.array(node["matrix"], dtype=float).reshape(4, 4).T
    m = np.eye(4)
    if "scale" in node:
        m = np.diag([*node["scale"], 1.0])
    if "rotation" in node:
        r = np.eye(4)
        r[:3, :3] = _quat_matrix(*node["rotation"])
        m = r @ m
    if "translation" in node:
        t = np.eye(4)
        t[:3, 3] = node["translation"]
        m = t @ m
    return m


class Glb:
    """A parsed .glb: `json`, `bin`, and `world[name]`, each named node's world matrix in the
    file's frame (y up)."""

    def __init__(self, data: bytes):
        magic, version, length = struct.unpack_from("<4sII", data, 0)
        assert magic == b"glTF" and version == 2 and length == len(data), (magic, version, length)
        self.json, self.bin = None, b""
        at = 12
        while at < len(data):
            n, kind = struct.unpack_from("<I4s", data, at)
            chunk = data[at + 8 : at + 8 + n]
            assert n % 4 == 0, "chunks are 4-byte aligned"
            if kind == b"JSON":
                self.json = json.loads(chunk)
            elif kind == b"BIN\x00":
                self.bin = chunk
            at += 8 + n
        assert self.json["asset"]["version"] == "2.0"
        nodes = self.json["nodes"]
        self.world, self.index = {}, {}
        stack = [(i, np.eye(4)) for i in self.json["scenes"][self.json.get("scene", 0)]["nodes"]]
        while stack:
            i, parent = stack.pop()
            w = parent @ local_matrix(nodes[i])
            name = nodes[i].get("name", "")
            self.world[name] = w
            self.index[name] = i
            stack.extend((c, w) for c in nodes[i].get("children", []))

    def accessor(self, i):
        """Accessor `i` as a numpy array (count × width)."""
        a = self.json["accessors"][i]
        view = self.json["bufferViews"][a["bufferView"]]
        fmt, size = COMPONENT[a["componentType"]]
        width = WIDTH[a["type"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        raw = self.bin[start : start + a["count"] * width * size]
        return np.frombuffer(raw, dtype="<" + fmt).reshape(a["count"], width)

    def primitives(self, name):
        """The primitives of node `name`'s mesh (empty without one)."""
        node = self.json["nodes"][self.index[name]]
        if "mesh" not in node:
            return []
        return self.json["meshes"][node["mesh"]]["primitives"]

    def z_up(self, name):
        """Node `name`'s world matrix in z-up coordinates: the root's turn (y up) taken off."""
        root = self.world["world"]
        return np.linalg.inv(root) @ self.world[name]
