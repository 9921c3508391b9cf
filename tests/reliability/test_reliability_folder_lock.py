"""One writer per run folder: the lock is the kernel's (``flock`` on the folder itself), so it
dies with its process and a SIGKILLed holder never blocks (here with a child holding the lock;
the resume of a killed run in test_reliability_resume shows it for ``ehst run``, where the
refusal of every other writer while a run writes is tested too).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from reliability_kit import child_env

from ehst.folder_lock import FolderBusy, folder_lock


def test_a_lock_dies_with_its_killed_holder(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from pathlib import Path; "
         "from ehst.folder_lock import folder_lock\n"
         f"with folder_lock(Path({str(tmp_path)!r})):\n"
         "    print('held', flush=True); time.sleep(120)"],
        env=child_env(), stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(FolderBusy, match=f"process {holder.pid} is writing"):
            with folder_lock(tmp_path):
                pass
        os.kill(holder.pid, signal.SIGKILL)
        assert holder.wait(timeout=30) == -signal.SIGKILL
    finally:
        if holder.poll() is None:
            holder.kill()
        holder.communicate()
    with folder_lock(tmp_path):  # free at once: the kernel dropped it with the process
        with pytest.raises(FolderBusy):  # and held again by this one (one writer, even here)
            with folder_lock(tmp_path):
                pass
    assert list(tmp_path.iterdir()) == []  # no lock file is ever written
