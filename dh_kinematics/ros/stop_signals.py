"""Stop signals during an executable's cleanup."""

import signal


def _do_nothing(signum, frame):
    """Take a stop signal that arrives while the process already stops."""


def ignore_stop_signals(signals=(signal.SIGINT, signal.SIGTERM)):
    """Make a further SIGINT / SIGTERM do nothing while the process cleans up.

    A Python handler that does nothing, not ``SIG_IGN``: a signal caught just before the switch
    (a SIGTERM followed at once by Ctrl-C, say) is handed to the interpreter's handler after
    it, and when that is ``SIG_IGN`` the interpreter prints "OSError: Signal 2 ignored due to
    race condition" with a traceback in the middle of a clean shutdown. A Ctrl-C still pending
    from before raises KeyboardInterrupt in ``signal.signal``: the switch is simply made again,
    so that once this returns no stop signal can interrupt the cleanup.
    """
    while True:
        try:
            for sig in signals:
                signal.signal(sig, _do_nothing)
            return
        except KeyboardInterrupt:
            continue
