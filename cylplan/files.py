"""Files and JSON, read and written safely: bounded sizes, regular files only, typed errors that name the field.

Scene files (``scene``), plan files (``plans``), the command line's outputs
(``__main__``) and the benchmark's reports (``bench``) all go through these:
a file is read only if it is a regular file of at most a given size, in
UTF-8, and JSON is parsed with ``json`` (never evaluated) with integers too
long to convert kept as ``HugeNumber``, which every check refuses. An output
is written to a temporary file beside its target and moved into place, so a
failure leaves no half-written file. Every refusal is a ``FieldError`` (a
``PathError``) naming the field, the value and the fix.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import secrets
import stat

from .errors import FieldError, PathError

#: Integers in a JSON file with more digits than this are not converted at all (see ``HugeNumber``).
MAX_INT_DIGITS = 40


class HugeNumber:
    """An integer too long to convert: JSON's ``parse_int`` returns this in its place, and every check refuses it.

    (Python refuses to convert integers of more than 4300 digits, and float()
    overflows at about 309; neither is a useful answer to a scene file.)
    """

    def __init__(self, digits: int, sign: str = ""):
        self.digits, self.sign = digits, sign

    @classmethod
    def of(cls, value: int) -> "HugeNumber":
        return cls(max(1, math.ceil(abs(value).bit_length() * math.log10(2))), "-" if value < 0 else "")

    def __repr__(self) -> str:
        return f"<{self.sign}integer of about {self.digits} digits>"


def _parse_int(text: str):
    digits = len(text.lstrip("-"))
    return int(text) if digits <= MAX_INT_DIGITS else HugeNumber(digits, "-" if text.startswith("-") else "")


def parse_json(text: str):
    """``json.loads`` for untrusted files: huge integers become ``HugeNumber``; errors are ``ValueError``."""
    try:
        return json.loads(text, parse_int=_parse_int)
    except RecursionError:
        raise ValueError("nested too deeply") from None


def json_problem(error: ValueError) -> str:
    """What is wrong with a JSON text, from the error ``parse_json`` raised, in a few words."""
    if isinstance(error, json.JSONDecodeError):
        return f"{error.msg} at line {error.lineno} column {error.colno}"
    return str(error)[:120]


def short_path(path) -> str:
    """A path as text, shortened in the middle when very long (a 5000-character name is one line, not a page)."""
    text = os.fsdecode(path) if isinstance(path, (str, bytes, os.PathLike)) else repr(path)
    return text if len(text) <= 200 else text[:120] + "…" + text[-60:]


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISLNK, "a symbolic link"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _reason(error: BaseException) -> str:
    return getattr(error, "strerror", None) or str(error)[:120] or type(error).__name__


def read_text_file(path, limit: int, fail) -> str:
    """The UTF-8 text of ``path``, which must be a regular file of at most ``limit`` bytes.

    FIFOs, devices (``/dev/zero``), folders and sockets are refused before a
    byte is read, so nothing blocks or fills memory; a file growing while read
    stops at ``limit`` + 1 bytes. ``fail(rule)`` makes the error raised.
    """
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            raise fail(f"it is {_kind(info.st_mode)}, and only regular files are read")
        if info.st_size > limit:
            raise fail(f"it has {info.st_size} bytes, more than the {limit} read")
        flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
        fd = os.open(path, flags)  # non-blocking: a FIFO swapped in after the stat cannot make open wait
    except FieldError:
        raise
    except (OSError, ValueError, TypeError) as error:  # ValueError: a NUL in the name; TypeError: not a path
        raise fail(_reason(error)) from None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise fail("it is not a regular file, and only regular files are read")
        chunks, total = [], 0
        while total <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
        if total > limit:
            raise fail(f"it has more than the {limit} bytes read")
    except OSError as error:
        raise fail(_reason(error)) from None
    finally:
        os.close(fd)
    try:
        return b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError as error:
        raise fail(f"it is not UTF-8 text ({error.reason} at byte {error.start})") from None


def _output_path(path, field_name: str, kind: str) -> pathlib.Path:
    """``path`` as a ``Path``; an empty name (which ``Path`` would read as ".") or a non-path is a PathError."""
    if isinstance(path, str) and not path.strip():
        raise PathError(field_name, path, f"must name a {kind}, not an empty string")
    try:
        return pathlib.Path(path)
    except TypeError:
        raise PathError(field_name, shortened(path), f"must be a {kind} path") from None


def check_output_path(path, field_name: str = "path") -> pathlib.Path:
    """``path`` as a ``Path`` if ``write_text_file`` may write there, else a ``PathError`` naming ``field_name``.

    Allowed: a new name in an existing folder, or an existing regular file
    (replaced). Refused: devices, FIFOs, sockets, folders, symbolic links, a
    missing folder, a name the system cannot take.
    """
    path = _output_path(path, field_name, "file")
    shown = short_path(path)
    folder = path.parent
    try:
        if path.name in ("", ".", ".."):
            raise PathError(field_name, shown, "must name a file, not a folder")
        folder_info = os.stat(folder)
        if not stat.S_ISDIR(folder_info.st_mode):
            raise PathError(field_name, shown, f"must be in a folder, but {short_path(folder)} is {_kind(folder_info.st_mode)}")
        try:
            info = os.lstat(path)
        except FileNotFoundError:
            return path
        if stat.S_ISLNK(info.st_mode):
            raise PathError(field_name, shown, "is a symbolic link: give the file itself (a link would be replaced by a file)")
        if not stat.S_ISREG(info.st_mode):
            raise PathError(field_name, shown, f"is {_kind(info.st_mode)}: only a regular file or a new name is written")
    except FieldError:
        raise
    except FileNotFoundError as error:
        raise PathError(field_name, shown, f"must be in an existing folder ({_reason(error)}: {short_path(folder)})") from None
    except (OSError, ValueError) as error:
        raise PathError(field_name, shown, f"cannot be written ({_reason(error)})") from None
    return path


def check_output_folder(path, field_name: str = "path", create: bool = True) -> pathlib.Path:
    """``path`` as a ``Path`` to a folder files may be written into (made if ``create`` and it is a new name in
    an existing folder), else a ``PathError`` naming ``field_name``. Refused: an empty name, a symbolic link,
    a file, a device or FIFO, a missing parent folder."""
    path = _output_path(path, field_name, "folder")
    shown = short_path(path)
    try:
        info = os.lstat(path)
    except FileNotFoundError:
        info = None
    except (OSError, ValueError) as error:
        raise PathError(field_name, shown, f"cannot be used ({_reason(error)})") from None
    if info is not None:
        if stat.S_ISLNK(info.st_mode):
            raise PathError(field_name, shown, "is a symbolic link: give the folder itself")
        if not stat.S_ISDIR(info.st_mode):
            raise PathError(field_name, shown, f"is {_kind(info.st_mode)}: give a folder, or a new name for one")
        return path
    try:
        parent = os.stat(path.parent)
    except (OSError, ValueError) as error:
        raise PathError(field_name, shown, f"must be in an existing folder ({_reason(error)}: "
                        f"{short_path(path.parent)})") from None
    if not stat.S_ISDIR(parent.st_mode):
        raise PathError(field_name, shown, f"must be in a folder, but {short_path(path.parent)} is {_kind(parent.st_mode)}")
    if create:
        try:
            os.mkdir(path)
        except OSError as error:
            raise PathError(field_name, shown, f"cannot be made ({_reason(error)})") from None
    return path


def write_text_file(path, text: str, field_name: str = "path") -> pathlib.Path:
    """Write ``text`` to ``path`` atomically, if ``check_output_path`` allows it.

    The text goes to a hidden temporary file beside the target, which is
    renamed over it only when complete (a rename replaces a link swapped in
    meanwhile, never what it points to), and is removed on any failure: no
    partial file is ever left.
    """
    try:
        data = text.encode("utf-8")
    except UnicodeEncodeError as error:
        raise PathError(field_name, short_path(pathlib.Path(path)), f"could not be written ({_reason(error)})") from None
    return write_bytes_file(path, data, field_name)


def write_bytes_file(path, data: bytes, field_name: str = "path") -> pathlib.Path:
    """Write ``data`` to ``path`` atomically, as ``write_text_file`` does (a PNG, say)."""
    path = check_output_path(path, field_name)
    partial = path.parent / f".{path.name[:60]}.{secrets.token_hex(6)}.partial"
    try:
        fd = os.open(partial, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
    except OSError as error:
        raise PathError(field_name, short_path(path), f"cannot be written ({_reason(error)})") from None
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(partial, path)
    except BaseException as error:
        try:
            os.unlink(partial)
        except OSError:
            pass
        if isinstance(error, (OSError, UnicodeEncodeError)):
            raise PathError(field_name, short_path(path), f"could not be written ({_reason(error)})") from None
        raise
    return path


# ------------------------------------------------------------------ checks


def shortened(value, limit: int = 60):
    """``value`` as an error shows it: itself, or its repr cut to ``limit`` characters (never a failure)."""
    try:
        text = repr(value)
    except (ValueError, RecursionError, OverflowError):  # a 5000-digit int, a structure nested too deep
        return f"<unprintable {type(value).__name__}>"
    return value if len(text) <= limit else text[:limit] + "…"
