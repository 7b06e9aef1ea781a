"""A real JupyterHub for the tests, on 127.0.0.1 only, and everything it starts ended with it.

JupyterHub (``jupyterhub`` from requirements.txt) with its configurable-http-proxy (npm,
installed by ``make`` into ``.hub-node/``), its built-in ``DummyAuthenticator`` (any name logs in)
and ``SimpleLocalProcessSpawner`` (each user's single-user server is a local process with its own
home folder under the test's temporary folder). The browser sees one port: the proxy's.

``jupyterhub(root, users, notebooks)`` yields a ``Hub``. It leaves no process behind when the block
ends, raises, or the test gets SIGINT or SIGTERM (both become KeyboardInterrupt while the Hub
runs, so pytest tears down); ``tests/hub_watchdog.py`` ends the Hub and all under it if the test
process is killed outright.
"""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import secrets
import signal
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request

import psutil
import pytest

from .browser import copy_without_outputs, free_port, skip_unless_ci

ROOT = pathlib.Path(__file__).resolve().parent.parent
PROXY = ROOT / ".hub-node" / "node_modules" / ".bin" / "configurable-http-proxy"
BIN = pathlib.Path(sys.executable).parent
WATCHDOG = pathlib.Path(__file__).with_name("hub_watchdog.py")
SERVICE = "cylplan-test"

CONFIG = """\
# Written by tests/hub_fixture.py for one test run.
c = get_config()  # noqa: F821
c.JupyterHub.ip = "127.0.0.1"
c.JupyterHub.port = {port}
c.JupyterHub.hub_ip = "127.0.0.1"
c.JupyterHub.hub_port = {hub_port}
c.JupyterHub.db_url = {db_url!r}
c.JupyterHub.cookie_secret_file = {cookie_secret_file!r}
c.JupyterHub.pid_file = {pid_file!r}
c.JupyterHub.cleanup_servers = True
c.JupyterHub.cleanup_proxy = True
c.ConfigurableHTTPProxy.command = [{proxy!r}]
c.ConfigurableHTTPProxy.api_url = "http://127.0.0.1:{proxy_api_port}"
c.ConfigurableHTTPProxy.pid_file = {proxy_pid_file!r}
c.JupyterHub.authenticator_class = "dummy"
c.Authenticator.allow_all = True
c.JupyterHub.spawner_class = "simple"
c.SimpleLocalProcessSpawner.home_dir_template = {home_template!r}
c.Spawner.cmd = [{singleuser!r}]
c.Spawner.args = {args!r}
c.Spawner.ip = "127.0.0.1"
c.Spawner.default_url = "/lab"
c.Spawner.environment = {{"CYLPLAN_RUNNING_AS_TEST": "1"}}
c.Spawner.start_timeout = 120
c.Spawner.http_timeout = 120
c.JupyterHub.services = [{{"name": {service!r}, "api_token": {token!r}}}]
c.JupyterHub.load_roles = [{{"name": {service!r}, "services": [{service!r}],
                             "scopes": ["admin:users", "admin:servers", "access:servers"]}}]
"""


def require_hub() -> None:
    """Skip with a reason when JupyterHub or its proxy is missing, except under CI, where that is a failure."""
    missing = []
    try:
        import jupyterhub  # noqa: F401
    except ImportError:
        missing.append("jupyterhub (requirements.txt)")
    if not PROXY.exists():
        missing.append("configurable-http-proxy (`make .hub-node/.configurable-http-proxy-5.3.0`, needs npm)")
    skip_unless_ci("the Hub tests", missing)


class Hub:
    """A running Hub: its one public address, its folders, a REST API client, the processes under it."""

    def __init__(self, root: pathlib.Path, port: int, token: str, process: subprocess.Popen):
        self.root, self.port, self.token, self.process = root, port, token, process
        self.url = f"http://127.0.0.1:{port}"

    def home(self, user: str) -> pathlib.Path:
        return self.root / "home" / user

    def log(self) -> str:
        return (self.root / "hub.log").read_text(errors="replace")

    def api(self, method: str, path: str, body: dict | None = None) -> dict | None:
        """Call the Hub's REST API (``/hub/api/...``) or a user's server (``/user/...``) with the test's service token."""
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(self.url + path, data=data, method=method,
                                         headers={"Authorization": f"token {self.token}"})
        with urllib.request.urlopen(request, timeout=30) as response:
            text = response.read()
        return json.loads(text) if text else None

    def processes(self) -> list[psutil.Process]:
        """The Hub and every live process under it (the proxy, servers, kernels and what they started)."""
        hub = psutil.Process(self.process.pid)
        return [hub, *hub.children(recursive=True)]

    def start_server(self, user: str, timeout: float = 120) -> None:
        """Create ``user`` and start their server through the REST API, as the Hub's spawn page does."""
        with contextlib.suppress(urllib.error.HTTPError):  # 409: the user exists
            self.api("POST", f"/hub/api/users/{user}")
        with contextlib.suppress(urllib.error.HTTPError):  # 400: already running or pending
            self.api("POST", f"/hub/api/users/{user}/server")
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            model = self.api("GET", f"/hub/api/users/{user}")
            if model.get("server") and not model.get("pending"):
                return
            time.sleep(0.5)
        raise RuntimeError(f"{user}'s server did not start in {timeout:.0f} s:\n{self.log()[-3000:]}")


def prepare_home(home: pathlib.Path, notebooks) -> None:
    """A student's home: the notebooks without outputs, JupyterLab without its news toast or cell windowing."""
    home.mkdir(parents=True, exist_ok=True)
    for notebook in notebooks:
        copy_without_outputs(pathlib.Path(notebook), home)
    labconfig = home / ".jupyter" / "labconfig"
    labconfig.mkdir(parents=True, exist_ok=True)
    (labconfig / "page_config.json").write_text(
        '{"disabledExtensions": {"@jupyterlab/apputils-extension:announcements": true}}')
    settings = home / ".jupyter" / "lab" / "user-settings" / "@jupyterlab" / "notebook-extension"
    settings.mkdir(parents=True, exist_ok=True)
    (settings / "tracker.jupyterlab-settings").write_text('{"windowingMode": "none"}')


@contextlib.contextmanager
def _signals_raise():
    """SIGTERM (and SIGINT, as usual) raise KeyboardInterrupt in the main thread while the Hub runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    previous = {s: signal.signal(s, interrupt) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


@contextlib.contextmanager
def jupyterhub(root: pathlib.Path, users=(), notebooks=(), timeout: float = 60, extra_config: str = ""):
    """Start a Hub serving each of ``users`` a home with ``notebooks``; yield a ``Hub``; end it and all under it.

    ``extra_config``: lines appended to the Hub's configuration (for example the course's exchange).
    """
    require_hub()
    root = pathlib.Path(root)
    root.mkdir(parents=True, exist_ok=True)
    for user in users:
        prepare_home(root / "home" / user, notebooks)
    port, token = free_port(), secrets.token_hex(16)
    config = CONFIG.format(
        port=port, hub_port=free_port(), proxy_api_port=free_port(), proxy=str(PROXY),
        db_url=f"sqlite:///{root / 'jupyterhub.sqlite'}", cookie_secret_file=str(root / "cookie_secret"),
        pid_file=str(root / "jupyterhub.pid"), proxy_pid_file=str(root / "proxy.pid"),
        home_template=str(root / "home" / "{username}"), singleuser=str(BIN / "jupyterhub-singleuser"),
        args=["--allow-root"] if os.geteuid() == 0 else [], service=SERVICE, token=token)
    (root / "jupyterhub_config.py").write_text(config + extra_config)
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    log = open(root / "hub.log", "w")
    with _signals_raise():
        process = subprocess.Popen([str(BIN / "jupyterhub"), "-f", str(root / "jupyterhub_config.py")],
                                   cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True)
        watchdog = subprocess.Popen([sys.executable, str(WATCHDOG), str(process.pid), str(os.getpid())],
                                    stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                    start_new_session=True)
        hub = Hub(root, port, token, process)
        hub.watchdog = watchdog
        seen: dict[int, psutil.Process] = {}
        failed = True
        try:
            assert watchdog.stdout.readline().strip() == "watching", "the Hub's watchdog did not start"
            deadline = time.monotonic() + timeout
            while True:
                try:
                    urllib.request.urlopen(f"{hub.url}/hub/api/", timeout=2).read()
                    break
                except OSError:
                    if process.poll() is not None or time.monotonic() > deadline:
                        raise RuntimeError("JupyterHub did not start:\n" + hub.log()[-3000:]) from None
                    time.sleep(0.3)
            yield hub
            failed = False
        finally:
            with contextlib.suppress(psutil.Error):
                seen.update((p.pid, p) for p in hub.processes())
            watchdog.stdin.close()  # the watchdog stops the Hub, waits for it, ends what is left
            try:
                report = json.loads(watchdog.stdout.readline() or "{}")
                watchdog.wait(timeout=60)
            except (ValueError, subprocess.TimeoutExpired):
                report = {}
                watchdog.kill()
                watchdog.wait()
            watchdog.stdout.close()
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(timeout=10)
            if process.poll() is None:
                process.kill()
                process.wait()
            log.close()
            _, left = psutil.wait_procs(list(seen.values()), timeout=5)
            for p in left:
                with contextlib.suppress(psutil.Error):
                    p.kill()
            if not failed:
                assert not left, f"processes left behind by the Hub: {[p.pid for p in left]}"
                assert report.get("killed") == [], f"the watchdog had to SIGKILL {report.get('killed')}"


def wait_for(predicate, timeout: float, what: str, interval: float = 0.2):
    """Poll ``predicate`` until it returns something true; raise naming ``what`` after ``timeout`` seconds."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"{what} within {timeout:.0f} s")


__all__ = ["Hub", "PROXY", "jupyterhub", "prepare_home", "require_hub", "wait_for"]
