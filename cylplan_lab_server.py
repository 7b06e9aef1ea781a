"""The Jupyter server's part in a drag: kernel messages reach the browser the moment they are written.

An explorer's drag is one round trip per move: the slider's value goes to the
kernel, the replan's drawing commands come back. Each reply is several small
websocket frames (the kernel's "busy", the widget's echo, the commands, the
words, "idle"). Tornado leaves Nagle's algorithm on for a websocket, so every
frame after the first waited for the browser to acknowledge the one before,
and a browser delays that acknowledgement: 40 ms on Linux. That was 40 ms in
every round trip, most of a drag's delay (README, "Where a drag's time goes").

This server extension sends kernel websockets' frames at once (TCP_NODELAY).
It is enabled by ``jupyter-config/jupyter_server_config.d/cylplan.json``,
which ``make``, Binder's ``postBuild`` and the Hub image copy into the
environment's ``etc/jupyter`` (an editable ``pip install`` installs no data
files), so every server started from it loads it. It wraps whatever
kernel-websocket class the server is configured with (a gateway's too) and
changes nothing else. It is a module beside the ``cylplan`` package, not in
it: importing ``cylplan.anything`` imports the library first (numpy, the
planner), 12 MB more in every student's server and a slower start.
"""

from __future__ import annotations


def _jupyter_server_extension_points() -> list[dict]:
    return [{"module": "cylplan_lab_server"}]


def _load_jupyter_server_extension(serverapp) -> None:
    settings = serverapp.web_app.settings
    base = settings.get("kernel_websocket_connection_class")
    if base is None or getattr(base, "sends_at_once", False):
        return
    settings["kernel_websocket_connection_class"] = sending_at_once(base)
    serverapp.log.info("cylplan: kernel websockets send each frame at once (TCP_NODELAY)")


def sending_at_once(base: type) -> type:
    """``base`` (a kernel-websocket connection class) whose websocket sends without Nagle's delay."""

    class SendingAtOnce(base):
        sends_at_once = True

        def connect(self):
            self.websocket_handler.set_nodelay(True)
            return super().connect()

    SendingAtOnce.__name__ = SendingAtOnce.__qualname__ = f"{base.__name__}SendingAtOnce"
    return SendingAtOnce
