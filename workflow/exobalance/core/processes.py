"""Processes that end with the job that started them: a job stopped by its scheduler (Ctrl-C,
SLURM's scancel or time limit, a kill) leaves none of its workers running."""
from __future__ import annotations

import ctypes
import os
import signal

PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """Call first in a child process: Linux kills it when its parent dies. Elsewhere nothing is
    set (the callers' own limits end their children)."""
    try:
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    except (AttributeError, OSError):
        return
    if os.getppid() != parent_pid:  # the parent died before prctl
        os._exit(1)
