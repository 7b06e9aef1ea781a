"""cylplan_lab_server: the Jupyter server sends a kernel's messages at once, so a drag's round trip is not held
up by Nagle's algorithm (40 ms each on Linux, behind the browser's delayed acknowledgement).

A real ``jupyter lab`` from this environment (which loads the extension from ``etc/jupyter``, as ``make lab``'s
does), a real kernel and a websocket client; the server's own socket is read from outside (tests/sockets.py).
The same server with the extension turned off shows the check can fail. No time is measured.
"""

from __future__ import annotations

import asyncio
import json
import sys
import urllib.request
import uuid

import pytest

from .browser import jupyter_lab
from .sockets import server_connections, sends_at_once

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the server's socket via /proc")]

WITHOUT_EXTENSION = "--ServerApp.jpserver_extensions=cylplan_lab_server=False"


def kernel_socket_sends_at_once(tmp_path, options: tuple[str, ...] = ()) -> tuple[bool, bool]:
    """Start a Lab and a kernel, talk to it over its websocket; whether the server's side of that websocket,
    and of a plain HTTP connection held open beside it, send at once."""
    from tornado.httpclient import HTTPRequest
    from tornado.websocket import websocket_connect

    with jupyter_lab(tmp_path, options=options) as (url, token):
        port = int(url.rsplit(":", 1)[1])
        request = urllib.request.Request(f"{url}/api/kernels?token={token}", data=b'{"name": "python3"}',
                                         method="POST", headers={"Content-Type": "application/json"})
        kernel = json.load(urllib.request.urlopen(request, timeout=60))["id"]

        async def talk() -> tuple[bool, bool]:
            socket_url = f"ws://127.0.0.1:{port}/api/kernels/{kernel}/channels?token={token}"
            channel = await websocket_connect(HTTPRequest(socket_url, request_timeout=120))
            message = {"header": {"msg_id": uuid.uuid4().hex, "msg_type": "kernel_info_request",
                                  "session": uuid.uuid4().hex, "username": "", "version": "5.3", "date": ""},
                       "parent_header": {}, "metadata": {}, "content": {}, "channel": "shell", "buffers": []}
            await channel.write_message(json.dumps(message))
            while json.loads(await asyncio.wait_for(channel.read_message(), 120))["msg_type"] != "kernel_info_reply":
                pass
            client_port = channel.stream.socket.getsockname()[1]
            # a plain HTTP connection, kept alive after its reply: it must stay as tornado leaves it
            reader, writer = await asyncio.open_connection("127.0.0.1", port)
            writer.write(f"GET /api/status?token={token} HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n".encode())
            await writer.drain()
            await reader.readuntil(b"\r\n\r\n")
            plain_port = writer.get_extra_info("sockname")[1]
            pid, connections = server_connections(port)
            answer = sends_at_once(pid, connections[client_port]), sends_at_once(pid, connections[plain_port])
            writer.close()
            channel.close()
            return answer

        return asyncio.run(talk())


def test_the_labs_kernel_websocket_sends_at_once_and_nothing_else_changes(tmp_path):
    websocket, plain = kernel_socket_sends_at_once(tmp_path)
    assert websocket, "the server's kernel websocket waits for Nagle's algorithm (is cylplan_lab_server loaded?)"
    assert not plain, "cylplan_lab_server changed a plain HTTP connection too"


def test_without_the_extension_the_kernel_websocket_waits_for_nagle(tmp_path):
    websocket, _ = kernel_socket_sends_at_once(tmp_path, (WITHOUT_EXTENSION,))
    assert not websocket, "the check cannot tell: a kernel websocket sends at once even without cylplan_lab_server"


def test_a_server_loading_the_extension_does_not_import_the_library():
    """A module beside the package: every student's server loads it, and the library (numpy, the planner) would
    cost each 12 MB and a slower start."""
    import subprocess

    loaded = subprocess.run([sys.executable, "-c", "import sys, cylplan_lab_server; "
                             "print(' '.join(m for m in sys.modules if m.split('.')[0] in ('cylplan', 'numpy')))"],
                            capture_output=True, text=True, timeout=60, check=True).stdout.split()
    assert loaded == [], loaded
