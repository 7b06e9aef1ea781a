"""A local server's own TCP connections, seen from outside it: which of them send at once (TCP_NODELAY).

Linux only. A connection is found from ``/proc/net/tcp`` and the server's
``/proc/<pid>/fd``; its socket is borrowed from the server's process with
``pidfd_getfd`` (the right to ptrace it: the same user, or root) and only its
option is read. Nothing is sent or received on it, and the copy is closed.
"""

from __future__ import annotations

import ctypes
import os
import socket

PIDFD_GETFD = 438  # the system call's number on x86-64 and arm64
LISTEN, ESTABLISHED = "0A", "01"


def tcp_sockets() -> dict[int, tuple[int, int, str]]:
    """Every IPv4 TCP socket of the machine: inode -> (local port, remote port, state)."""
    table = {}
    with open("/proc/net/tcp") as rows:
        next(rows)
        for row in rows:
            fields = row.split()
            table[int(fields[9])] = (int(fields[1].rsplit(":", 1)[1], 16), int(fields[2].rsplit(":", 1)[1], 16),
                                     fields[3])
    return table


def socket_fds(pid: int) -> dict[int, int]:
    """socket inode -> file descriptor, for one process."""
    found = {}
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if link.startswith("socket:["):
            found[int(link[8:-1])] = int(fd)
    return found


def server_connections(port: int) -> tuple[int, dict[int, int]]:
    """The process listening on ``port``, and its accepted connections: remote port -> its file descriptor."""
    table = tcp_sockets()
    listening = {inode for inode, (local, _, state) in table.items() if local == port and state == LISTEN}
    for pid in (int(p) for p in os.listdir("/proc") if p.isdigit()):
        try:
            fds = socket_fds(pid)
        except OSError:
            continue
        if listening & fds.keys():
            return pid, {table[inode][1]: fd for inode, fd in fds.items()
                         if inode in table and table[inode][0] == port and table[inode][2] == ESTABLISHED}
    raise LookupError(f"no process of this machine listens on port {port}")


def sends_at_once(pid: int, fd: int) -> bool:
    """Whether the socket ``fd`` of process ``pid`` has TCP_NODELAY set."""
    libc = ctypes.CDLL(None, use_errno=True)
    pidfd = os.pidfd_open(pid)
    try:
        borrowed = libc.syscall(PIDFD_GETFD, pidfd, fd, 0)
        if borrowed < 0:
            error = ctypes.get_errno()
            raise OSError(error, f"pidfd_getfd of fd {fd} of process {pid}: {os.strerror(error)}")
        with socket.socket(fileno=borrowed) as copy:
            return bool(copy.getsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY))
    finally:
        os.close(pidfd)
