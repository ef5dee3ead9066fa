"""Start ``deniednav train`` in a subprocess and SIGKILL it once its run has a checkpoint of at least N steps."""

import signal
import subprocess
import time

from deniednav.training.run_dir import RunDir


def kill_after_checkpoint(args: list[str], run: RunDir, steps: int, timeout: float = 180.0) -> None:
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if run.state_file.is_file() and run.read_state().steps >= steps:
            break
        time.sleep(0.05)
    assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
    proc.send_signal(signal.SIGKILL)
    proc.wait()
