"""What the hardware tests share: the emulator's own record of executed sets, and a trajectory to stream."""

import numpy as np


def executed(log_path):
    """The set indices the emulator executed, in the order it executed them (its own --log)."""
    return [int(line.split()[1]) for line in log_path.read_text().splitlines() if line.startswith("set ")]


def trajectory(n):
    """n joint sets on a straight joint-space line, well inside the default arm's limits."""
    t = np.linspace(0, 1, n)[:, None]
    return np.array([0.5, 100.0, 100.0, 0.0]) + t * np.array([0.6, 100.0, 150.0, 0.2])
