"""meshcat's zmq/websocket server, bound to 127.0.0.1 only (run by ``cylplan.viz.classic``).

meshcat-python's own server listens on every interface whatever its URL says;
this one passes ``address="127.0.0.1"`` to tornado. Run as
``python -m cylplan.viz._meshcat_server [--parent-pid PID]``; it prints
``zmq_url=`` and ``web_url=``. With ``--parent-pid`` it exits as soon as that
process is no longer its parent or its stdin (a pipe from the parent) reaches
end of file: it dies with the process that started it, whatever kills that.
"""

from __future__ import annotations

import argparse
import os
import threading
import time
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


def watch_parent(parent_pid: int) -> None:
    """Exit the whole process when ``parent_pid`` is gone (re-parented) or stdin closes."""

    def pid_watch():
        while True:
            if os.getppid() != parent_pid:
                os._exit(0)
            time.sleep(0.1)

    def stdin_watch():
        try:
            while os.read(0, 4096):
                pass
        except OSError:
            pass
        os._exit(0)

    if os.getppid() != parent_pid:
        os._exit(0)
    threading.Thread(target=pid_watch, daemon=True).start()
    threading.Thread(target=stdin_watch, daemon=True).start()


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m cylplan.viz._meshcat_server")
    parser.add_argument("--parent-pid", type=int, default=None, help="exit when this process is gone")
    args = parser.parse_args(argv)
    if args.parent_pid is not None:
        watch_parent(args.parent_pid)
    bridge = LoopbackBridge(host=HOST)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
