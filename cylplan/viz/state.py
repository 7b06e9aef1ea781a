"""The compacted meshcat scene: what every new view (or a saved page) must be sent to show the same thing.

Commands are packed exactly as meshcat's own server forwards them to the
browser (msgpack of ``command.lower()``). Per path only the last object, the
last value of each property and the last transform are kept; a delete drops
the whole subtree; only the last animation is kept.
"""

from __future__ import annotations

import umsgpack


def pack(command) -> bytes:
    """The bytes meshcat's viewer decodes with ``handle_command_bytearray``."""
    return umsgpack.packb(command.lower())


class SceneState:
    """The compacted scene, in the order paths were first drawn."""

    def __init__(self):
        self.nodes: dict[str, dict] = {}
        self.animation: bytes | None = None

    def apply(self, command) -> bytes:
        """Record one command; returns its packed bytes for sending."""
        data = command.lower()
        packed = umsgpack.packb(data)
        kind, path = data["type"], data.get("path", "")
        if kind == "delete":
            prefix = path.rstrip("/") + "/"
            for key in [k for k in self.nodes if k == path or k.startswith(prefix)]:
                del self.nodes[key]
            if path in ("", "/"):
                self.nodes.clear()
        elif kind == "set_animation":
            self.animation = packed
        else:
            node = self.nodes.setdefault(path, {"object": None, "properties": {}, "transform": None})
            if kind == "set_object":
                node["object"] = packed
                node["properties"] = {}
            elif kind == "set_transform":
                node["transform"] = packed
            elif kind == "set_property":
                node["properties"][data["property"]] = packed
        return packed

    def apply_all(self, commands) -> list[bytes]:
        return [self.apply(c) for c in commands]

    def replay(self) -> list[bytes]:
        """Every packed command needed to rebuild the scene from nothing."""
        out = []
        for node in self.nodes.values():
            if node["object"] is not None:
                out.append(node["object"])
            out.extend(node["properties"].values())
            if node["transform"] is not None:
                out.append(node["transform"])
        if self.animation is not None:
            out.append(self.animation)
        return out

    def clear(self) -> None:
        self.nodes.clear()
        self.animation = None
