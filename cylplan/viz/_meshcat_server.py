"""meshcat's zmq/websocket server, bound to 127.0.0.1 only (run by ``cylplan.viz.classic``).

meshcat-python's own server listens on every interface whatever its URL says;
this one passes ``address="127.0.0.1"`` to tornado. Run as
``python -m cylplan.viz._meshcat_server``; it prints ``zmq_url=`` and ``web_url=``.
"""

from __future__ import annotations

import warnings

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)  # meshcat's zmq.eventloop import
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

HOST = "127.0.0.1"


class LoopbackBridge(ZMQWebSocketBridge):
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kwargs: listen(port, address=HOST, **kwargs)
        return app


def main() -> None:
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
