"""Exercises that check themselves: each checker runs a student's function against the library.

A checker returns a ``Feedback`` (printed nicely in a notebook) saying whether
the function agrees with cylplan on many random cases, and if not, the first
case where it does not, with the expected and the received values. A function
that still raises ``NotImplementedError`` is reported as not attempted.
"""

from .checks import (Feedback, check_arm_hits, check_fk, check_ik, check_in_workspace, check_line_in_workspace,
                     check_segment_hits, check_step)

__all__ = ["Feedback", "check_arm_hits", "check_fk", "check_ik", "check_in_workspace", "check_line_in_workspace",
           "check_segment_hits", "check_step"]
