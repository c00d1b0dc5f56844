"""A stop signal during cleanup does nothing, even one caught just before the switch."""

import subprocess
import sys
import textwrap

import pytest

# Python's own C-level signal handler run by hand after the switch: what rclpy's handler does
# when it chains to the handler it saved at init while a signal races the cleanup.
_LATE_SIGNAL = textwrap.dedent("""
    import ctypes, os, signal, sys, time
    from dh_kinematics.ros.stop_signals import ignore_stop_signals
    # Python's own handler, whatever this process inherited (a job started in the background
    # by a shell starts with SIGINT ignored, and Python then installs none)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    libc = ctypes.CDLL(None)
    libc.signal.restype = ctypes.c_void_p
    libc.signal.argtypes = [ctypes.c_int, ctypes.c_void_p]
    saved = libc.signal(signal.SIGINT, None)
    libc.signal(signal.SIGINT, saved)
    python_handler = ctypes.CFUNCTYPE(None, ctypes.c_int)(saved)
    if sys.argv[1] == 'SIG_IGN':
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    else:
        ignore_stop_signals()
    python_handler(signal.SIGINT)
    sum(range(1000))                          # the interpreter runs pending handlers here
    for sig in (signal.SIGINT, signal.SIGTERM):
        os.kill(os.getpid(), sig)
        time.sleep(0.05)
    print('still running')
""")


@pytest.mark.parametrize('mode', ['SIG_IGN', 'ignore_stop_signals'])
def test_a_signal_caught_before_the_switch_is_dropped_quietly_only_by_ignore_stop_signals(mode):
    proc = subprocess.run([sys.executable, '-c', _LATE_SIGNAL, mode], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == 'still running\n'
    if mode == 'SIG_IGN':     # the failure mode itself, reproduced: the test can see it
        assert 'Signal 2 ignored due to race condition' in proc.stderr
    else:
        assert proc.stderr == ''
