"""The process a student's answer runs in, alone (started by ``cylplan.lessons.sandbox``; never imported).

It reads one request (JSON) on stdin: the answer (a function pickled by value in
the student's kernel, or the source of the notebook's cells), the plain inputs of
every case, and the few library modules the exercise lets the answer use. It then
locks itself down before any student code runs:

* no cylplan module is loaded but those tools, so the reference for the exercise is
  not in the process; importing any other cylplan module, or opening the
  package's or the course's files, is refused by an audit hook (which Python code
  cannot remove);
* it may not start processes, load C libraries (ctypes), open sockets, write or
  delete files, or signal any process but itself;
* where the system allows, the operating system keeps it apart as well
  (``isolation.isolate``): mount, user and PID namespaces, no capability, and not root;
* its address space and CPU time are limited;
* what it prints goes to the parent, which keeps the first few kilobytes.

Each case's return value goes back as plain JSON (numbers, text, arrays, nested
lists), so the parent never unpickles anything an answer made. The expected
values never enter this process: the parent judges.
"""

import base64
import builtins
import io
import json
import math
import os
import resource
import signal
import sys
import time
import types

import numpy as np

MAX_NUMBERS = 1_000_000  #: the most numbers one return value may carry back (about 20 MB of JSON)


# ----------------------------------------------------------------------------- the channel to the parent
def _open_channel():
    """A private copy of stdout for the results; fd 1 and 2 then both go to the parent's capture pipe."""
    channel = os.fdopen(os.dup(1), "w", buffering=1, encoding="utf-8")
    os.dup2(2, 1)
    sys.stdout = io.TextIOWrapper(os.fdopen(1, "wb", buffering=0), encoding="utf-8", errors="replace",
                                  line_buffering=True)
    return channel


def _send(channel, message: dict) -> None:
    channel.write(json.dumps(message, allow_nan=True) + "\n")
    channel.flush()


# ----------------------------------------------------------------------------- inputs
class Arm:
    """The arm an answer is given when the exercise is about the arm itself: its numbers and nothing else."""

    _FIELDS = ("d1", "a2", "a3", "d4", "q1_limits", "q2_limits", "q3_limits", "q4_limits")
    __slots__ = _FIELDS

    def __init__(self, **fields):
        for name in self._FIELDS:
            value = fields[name]
            object.__setattr__(self, name, tuple(float(v) for v in value) if name.endswith("limits") else float(value))

    @property
    def limits(self):
        return np.array([self.q1_limits, self.q2_limits, self.q3_limits, self.q4_limits])

    def __getattr__(self, name):
        raise AttributeError(f"the arm given to your function carries only its numbers (d1, a2, a3, d4, the limits "
                             f"q1_limits … q4_limits and limits), not {name!r}: this exercise is to write it")

    def __setattr__(self, name, value):
        raise AttributeError("the arm given to your function is read-only")

    def __repr__(self):
        return (f"Arm(d1={self.d1:g}, a2={self.a2:g}, a3={self.a3:g}, d4={self.d4:g}, "
                f"q1_limits={self.q1_limits}, q2_limits={self.q2_limits}, q3_limits={self.q3_limits})")


class Link:
    """``send(line) -> reply or None``: a frame to the controller the checker keeps in its own process.

    The controller (the emulator, with the case's faults) lives in the parent,
    which judges from it what arrived and what moved; this process only carries
    the bytes there and back.
    """

    def __init__(self, channel, replies):
        self._channel, self._replies = channel, replies

    def __call__(self, line):
        if not isinstance(line, (bytes, bytearray)):
            raise TypeError(f"send takes the frame as bytes, not {type(line).__name__}")
        if len(line) > 4096:
            raise ValueError("a frame is at most 120 bytes; send was given more than 4096")
        _send(self._channel, {"send": base64.b64encode(bytes(line)).decode("ascii")})
        reply = json.loads(self._replies.readline() or "null")
        return None if reply is None else base64.b64decode(reply)

    def __repr__(self):
        return "<send: a link to the controller>"


def decode_input(value, tools, link=None):
    """The parent's plain encoding of an input back into arrays, tuples, arms, cylinders and the link."""
    if isinstance(value, dict) and "__link__" in value:
        return link
    if isinstance(value, dict):
        if "__nd__" in value:
            return np.array(value["__nd__"], dtype=float).reshape(value["shape"])
        if "__tuple__" in value:
            return tuple(decode_input(v, tools, link) for v in value["__tuple__"])
        if "__arm__" in value:
            fields = value["__arm__"]
            if "cylplan.arm" in tools:
                return sys.modules["cylplan.arm"].Arm(**fields)
            return Arm(**fields)
        if "__cylinder__" in value:
            x, y, r, h = value["__cylinder__"]
            if "cylplan.obstacles" in tools:
                return sys.modules["cylplan.obstacles"].Cylinder(x, y, r, h)
            return (x, y, r, h)
        return {k: decode_input(v, tools, link) for k, v in value.items()}
    if isinstance(value, list):
        return [decode_input(v, tools, link) for v in value]
    return value


# ----------------------------------------------------------------------------- return values
class TooBig(Exception):
    pass


def plain(value, budget):
    """A return value as tagged JSON: what it is, and its numbers or text (``budget``: numbers left)."""
    if value is None:
        return {"t": "none"}
    if isinstance(value, (bool, np.bool_)):
        return {"t": "bool" if isinstance(value, bool) else "npbool", "v": bool(value)}
    if isinstance(value, (int, np.integer)):
        number = int(value)
        return {"t": "int", "v": number if abs(number) < 2 ** 62 else float(number)}
    if isinstance(value, (float, np.floating)):
        return {"t": "float", "v": float(value)}
    if isinstance(value, str):
        if len(value) > 100_000:
            raise TooBig(f"a text of {len(value)} characters")
        return {"t": "str", "v": value}
    if isinstance(value, (bytes, bytearray)):
        if len(value) > 100_000:
            raise TooBig(f"{len(value)} bytes")
        return {"t": "bytes", "v": base64.b64encode(bytes(value)).decode("ascii")}
    if type(value) is np.ndarray:
        return _array(value, budget)
    if type(value) in (list, tuple):
        if len(value) > budget[0]:
            raise TooBig(f"a {type(value).__name__} of {len(value)} items")
        budget[0] -= len(value)
        return {"t": type(value).__name__, "v": [plain(v, budget) for v in value]}
    if type(value) is dict:
        if not all(isinstance(k, str) for k in value):
            return _opaque(value, budget)
        budget[0] -= len(value)
        return {"t": "dict", "v": {k: plain(v, budget) for k, v in value.items()}}
    return _opaque(value, budget)


def _array(array, budget):
    if array.size > budget[0]:
        raise TooBig(f"an array of shape {array.shape}")
    budget[0] -= array.size
    kind = array.dtype.kind
    if kind == "b":
        return {"t": "nd", "dtype": "bool", "shape": list(array.shape), "v": array.reshape(-1).tolist()}
    if kind in "iuf":
        return {"t": "nd", "dtype": "float" if kind == "f" else "int", "shape": list(array.shape),
                "v": array.astype(float).reshape(-1).tolist()}
    return _opaque(array, budget)


def _opaque(value, budget):
    """Anything else: its type, a short repr, and its numbers if numpy can read it as floats."""
    described = {"t": "other", "type": type(value).__name__}
    try:
        described["repr"] = repr(value)[:80]
    except BaseException as error:  # noqa: BLE001 - a repr that raises is the answer's own business
        described["repr"] = f"<repr raised {type(error).__name__}>"
    try:
        array = np.asarray(value, dtype=float)
        if array.size > budget[0]:
            raise TooBig(f"an array of shape {array.shape}")
        budget[0] -= array.size
        described["array"] = {"shape": list(array.shape), "v": array.reshape(-1).tolist()}
    except TooBig:
        raise
    except BaseException as error:  # noqa: BLE001 - __array__, __len__ or __float__ raising: say so
        described["array_error"] = f"{type(error).__name__}: {str(error)[:120]}"
    return described


# ----------------------------------------------------------------------------- the lockdown
class Refused(PermissionError):
    """What the lockdown raises: the answer tried something the check does not allow."""


class RefusedFrame(ValueError):
    """Refused frame access; a ValueError so that the standard library's guarded uses fall back quietly."""


PROCESS_EVENTS = ("subprocess.Popen", "os.system", "os.exec", "os.posix_spawn", "os.spawn", "os.fork",
                  "os.forkpty", "pty.spawn", "os.startfile", "_posixsubprocess")
CHANGE_EVENTS = ("os.remove", "os.rename", "os.rmdir", "os.mkdir", "os.truncate", "os.chmod", "os.chown", "os.link",
                 "os.symlink", "os.utime", "shutil.", "os.chflags", "os.mkfifo", "os.mknod", "os.setxattr",
                 "os.removexattr", "resource.setrlimit", "resource.prlimit")
INTROSPECTION_EVENTS = ("sys._getframe", "sys._current_frames", "sys._current_exceptions", "gc.get_objects",
                        "gc.get_referrers", "gc.get_referents", "sys.settrace", "sys.setprofile")
FRAME_ATTRIBUTES = ("tb_frame", "gi_frame", "cr_frame", "ag_frame", "f_back")
REFUSED_MODULES = ("_posixsubprocess", "_ctypes", "ctypes", "_xxsubinterpreters", "_testcapi", "_testinternalcapi",
                   "_cffi_backend", "cffi", "_testbuffer", "_xxinterpchannels")


class Unavailable:
    """Meta-path finder: any cylplan module the exercise does not provide imports as a placeholder.

    So an answer that merely carries a reference to the library (a dict of helpers
    that mentions ``cylplan.collision``) still loads, and one that uses it reads
    "… is not available". The real modules cannot load behind its back: their files
    are closed by the lockdown.
    """

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] != "cylplan" or name in sys.modules:
            return None
        import importlib.machinery

        return importlib.machinery.ModuleSpec(name, self, is_package=True)

    def create_module(self, spec):
        module = types.ModuleType(spec.name)
        module.__path__ = []

        def missing(attribute):
            if attribute.startswith("__"):
                raise AttributeError(attribute)
            raise AttributeError(f"{spec.name}.{attribute} is not available to the answer while the check runs: "
                                 f"write it yourself")

        module.__getattr__ = missing
        return module

    def exec_module(self, module):
        pass


def make_lockdown(allowed_modules, blocked_roots, allowed_roots):
    """The audit hook that refuses whatever could reach the grader, a reference answer or the course's files.

    Everything it needs is bound here, in its closure, and nothing keeps a
    reference to it but the interpreter's hook list: frames and the garbage
    collector's lists, the two ways back to it, are refused too.
    """
    allowed, blocked, open_roots = frozenset(allowed_modules), tuple(blocked_roots), tuple(allowed_roots)
    # Every name the hook uses is bound here, never looked up in this module's globals at call time: an answer
    # can rebind globals (import __main__), not a closure it cannot reach.
    process_events, change_events, introspection = PROCESS_EVENTS, CHANGE_EVENTS, INTROSPECTION_EVENTS
    frame_attributes, refused_modules = FRAME_ATTRIBUTES, REFUSED_MODULES
    refused, refused_frame, is_absolute, any_of = Refused, RefusedFrame, os.path.isabs, any
    pid, pgid, devnull = os.getpid(), os.getpgid(0), os.devnull
    realpath, fsdecode, sep = os.path.realpath, os.fsdecode, os.sep
    write_flags = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND
    is_a, text = isinstance, str

    def under(real, roots):
        for root in roots:
            if real == root or real.startswith(root + sep):
                return True
        return False

    def closed(path):
        if is_a(path, int):
            return False
        try:
            real = realpath(fsdecode(path))
        except (TypeError, ValueError):
            return False
        return not under(real, open_roots) and under(real, blocked)

    def lockdown(event, args):
        if event == "import":
            name = text(args[0])
            top = name.split(".")[0]
            if top in refused_modules or (len(args) > 1 and args[1] is not None and closed(args[1])):
                raise ImportError(f"{name} is not available to the answer while the check runs: write it yourself")
        elif event == "open":
            path, mode = args[0], text(args[1] or "r")
            flags = args[2] if len(args) > 2 and is_a(args[2], int) else 0
            if (any_of(c in mode for c in "wax+") or flags & write_flags) and not (
                    is_a(path, int) or fsdecode(path) == devnull):
                raise refused("the answer may not write files while the check runs")
            if not is_a(path, int) and not is_absolute(fsdecode(path)):
                raise refused("the answer may open files by their full path only while the check runs")
            if closed(path):
                raise refused("the course's and the library's files are closed to the answer while the check runs")
        elif event in ("os.listdir", "os.scandir") and args and args[0] is not None and (
                closed(args[0]) or not is_a(args[0], int) and not is_absolute(fsdecode(args[0]))):
            raise refused("the course's and the library's folders are closed to the answer while the check runs")
        elif event.startswith(process_events):
            raise refused("the answer may not start processes while the check runs")
        elif event.startswith(change_events):
            raise refused("the answer may not change files or limits while the check runs")
        elif event.startswith(introspection):
            raise refused_frame(f"{event} is not available to the answer while the check runs")
        elif event == "object.__getattr__" and text(args[1]) in frame_attributes:
            raise refused_frame("frames are not available to the answer while the check runs")
        elif event.startswith(("ctypes", "socket.", "sys.addaudithook", "cpython.run_", "sys.remote_exec")):
            raise refused(f"{event} is not available to the answer while the check runs")
        elif event == "os.kill" and args[0] != pid:
            raise refused("the answer may signal only its own process")
        elif event == "os.killpg" and args[0] != pgid:
            raise refused("the answer may signal only its own process")

    return lockdown


def _limit_resources(memory_mb: int, cpu_seconds: int) -> None:
    limit = memory_mb * 1024 * 1024
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds + 1))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def _preload(tools, package_dir):
    """Load the exercise's tools (and only them) from the package, without running cylplan/__init__."""
    package = types.ModuleType("cylplan")
    package.__path__ = [package_dir]
    package.__doc__ = "cylplan, as the check provides it: only the tools this exercise lets the answer use"
    sys.modules["cylplan"] = package

    def missing(name):
        if name.startswith("__"):
            raise AttributeError(name)
        raise AttributeError(f"cylplan.{name} is not available to the answer while the check runs: write it yourself")

    package.__getattr__ = missing
    for name in tools:
        if name.startswith("facade:"):
            continue
        __import__(name)
    lessons = types.ModuleType("cylplan.lessons")
    lessons.check = _not_here
    sys.modules["cylplan.lessons"] = package.lessons = lessons
    if "facade:virtual_goal" in tools:
        facade = types.ModuleType("cylplan.virtual_goal")
        facade.segment_in_workspace = _segment_in_workspace
        sys.modules["cylplan.virtual_goal"] = package.virtual_goal = facade
    return package


def _segment_in_workspace(arm, p_a, p_b):
    """cylplan.virtual_goal.segment_in_workspace, as the check provides it (the arm's own exact test)."""
    return arm.geometry.segment_in_workspace((float(p_a[0]), float(p_a[1]), float(p_a[2])),
                                             (float(p_b[0]), float(p_b[1]), float(p_b[2])))


class _NotGraded:
    def points(self, max_points):
        return 0.0

    def __str__(self):
        return "(the checker grades this cell from the notebook)"


def _not_here(*args, **kwargs):
    return _NotGraded()


# ----------------------------------------------------------------------------- loading the answer
def _compile_cell(source: str, number: int):
    """A cell's code; IPython's %magics and !commands become comments (the check runs plain Python)."""
    try:
        return compile(source, f"<cell {number}>", "exec")
    except SyntaxError:
        lines = ["# " + line if line.lstrip().startswith(("%", "!")) else line for line in source.splitlines()]
        return compile("\n".join(lines), f"<cell {number}>", "exec")


def load_from_cells(channel, cells, function_name):
    """Run the notebook's cells in order, as the kernel would, then take the function by its name."""
    namespace = {"__name__": "__main__", "__builtins__": builtins}
    notes = []
    for number, source in cells:
        _send(channel, {"cell": number})
        try:
            exec(_compile_cell(source, number), namespace)
        except KeyboardInterrupt:
            raise
        except BaseException as error:  # noqa: BLE001 - a cell that fails in the notebook fails here too
            notes.append(f"cell {number} raised {type(error).__name__}: {str(error)[:120]}")
    return namespace.get(function_name), notes


def load_pickled(data: str):
    """The function as the student's kernel pickled it by value (cloudpickle), with the globals it uses."""
    import pickle

    return pickle.loads(base64.b64decode(data)), []


# ----------------------------------------------------------------------------- the run
def _isolation():
    """``isolation.py`` beside this file, loaded by path: importing it through ``cylplan`` would run the
    package's ``__init__``, and with it the library the answer must not reach."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("cylplan_isolation",
                                                  os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                               "isolation.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> None:
    request = json.loads(sys.stdin.readline())
    channel = _open_channel()
    tools = request["tools"]
    _preload(tools, request["package_dir"])
    import cloudpickle  # noqa: F401 - loaded before the lockdown, from the environment
    import pickle  # noqa: F401

    link = Link(channel, sys.stdin)
    cases = [decode_input(args, tools, link) for args in request["cases"]]
    allowed = {name for name in sys.modules if name.split(".")[0] == "cylplan"}
    sys.meta_path.insert(0, Unavailable())
    isolation = _isolation().isolate(request.get("hidden_dirs", []))
    _limit_resources(request["memory_mb"], request["cpu_seconds"])
    sys.addaudithook(make_lockdown(allowed, request["blocked_roots"], request["allowed_roots"]))
    try:
        payload = request["answer"]
        if payload["kind"] == "cells":
            function, notes = load_from_cells(channel, payload["cells"], payload["function"])
        else:
            function, notes = load_pickled(payload["data"])
    except BaseException as error:  # noqa: BLE001 - the answer could not even be rebuilt: say why
        _send(channel, {"fatal": f"{type(error).__name__}: {str(error)[:200]}"})
        return
    if not callable(function):
        _send(channel, {"fatal": "not callable", "kind": type(function).__name__, "notes": notes})
        return
    _send(channel, {"ready": True, "notes": notes, "isolation": isolation})
    takes_case = request["takes_case"]
    for index, args in enumerate(cases):
        started = time.process_time()
        try:
            value = function(*args) if takes_case else function()
        except NotImplementedError:
            _send(channel, {"case": index, "outcome": "not_implemented"})
            continue
        except BaseException as error:  # noqa: BLE001 - a student's bug (even sys.exit()): a sentence, not a crash
            _send(channel, {"case": index, "outcome": "raised", "error": type(error).__name__,
                            "message": str(error)[:200]})
            continue
        try:
            encoded = plain(value, [MAX_NUMBERS])
        except TooBig as error:
            encoded = {"t": "toobig", "what": str(error)}
        except BaseException as error:  # noqa: BLE001 - a return value that cannot be read
            encoded = {"t": "other", "type": type(value).__name__,
                       "array_error": f"{type(error).__name__}: {str(error)[:120]}"}
        _send(channel, {"case": index, "outcome": "value", "value": encoded,
                        "cpu": round(time.process_time() - started, 6)})
    _send(channel, {"done": True})


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        main()
    except BrokenPipeError:
        os._exit(0)
    sys.stdout.flush()
    os._exit(0)  # skip interpreter teardown: an answer's objects with __del__ get no last word
