"""Process set-up, spin and shutdown of ``dh_kinematics_node``."""

import faulthandler
import gc
import sys
import traceback

import rclpy
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor

from .node import DhKinematicsNode, JOINT_STATE_QOS
from .rclpy_adapter import RclpyContractError
from .stop_signals import ignore_stop_signals
from ..kernels.stream_loop import NoStreamLoop
from ..robot import RobotModelError

#: Executor threads: IK handlers wait for workers without holding one, so a few serve every
#: request, the FK service and the parameter services.
EXECUTOR_THREADS = 4


def main(args=None):
    """Run the node until SIGINT / SIGTERM; exit status 1 with one fatal line on a bad robot.

    (Also where the stream thread cannot run: an extension built without rcl, an rclpy
    whose private parts changed.)
    """
    faulthandler.enable()  # a crash prints every thread's Python stack
    rclpy.init(args=args)
    executor = MultiThreadedExecutor(num_threads=EXECUTOR_THREADS)
    try:
        node = DhKinematicsNode()
    except (RobotModelError, ValueError, NoStreamLoop, RclpyContractError) as exc:
        rclpy.logging.get_logger('dh_kinematics').fatal(f'cannot start: {exc}')
        _end_rclpy()
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):   # Ctrl-C while starting
        _end_rclpy()
        return 0
    try:
        executor.add_node(node)
        # Everything loaded so far (rclpy, numpy, messages: ~1e5 objects) is permanent:
        # without this a full collection walks it all, a 38 ms pause (measured) in /tf.
        gc.collect()
        gc.freeze()
        node.stream.start()
        spin(executor, node.get_logger())
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # A second Ctrl-C (or SIGTERM after SIGINT) can still land in the few bytecodes before
        # ignore_stop_signals takes over: every step is idempotent, so cleanup starts again.
        while True:
            try:
                _shutdown(node, executor)
                break
            except KeyboardInterrupt:
                continue
    return 0


def spin(executor, logger):
    """Spin until shutdown; an exception escaping a callback is logged and spinning goes on.

    rclpy's executors re-raise a callback's exception from ``spin``: a failed ``send_response``
    to a vanished client, say, would otherwise end the node. An exception once the context is
    shut down ends spinning quietly: the shutdown raced the executor.
    """
    while executor.context.ok():
        try:
            executor.spin()
        except (KeyboardInterrupt, ExternalShutdownException):
            raise
        except Exception:  # noqa: B902 -- the node keeps serving
            if not executor.context.ok():
                return   # raised by the shutdown itself (a signal racing the executor's wait)
            logger.error(f'callback failed, still serving:\n{traceback.format_exc()}',
                         throttle_duration_sec=1.0)


def _shutdown(node, executor):
    ignore_stop_signals()
    # Stop the IK workers and the publishing thread first, then the services; destroy the
    # nodes only once no executor can touch them (destroying entities under a waiting
    # executor can crash).
    node.shutdown_ik()
    node.objects.stop()
    node.stream.shutdown()
    # the stream node's logger: no rosout, whose publisher Ctrl-C has already invalidated
    node.io.get_logger().info(node.stream.summary(JOINT_STATE_QOS.depth))
    node.io.get_logger().info(node.objects.summary())
    executor.shutdown(timeout_sec=10)
    node.io.destroy_node()  # destroy_node is idempotent
    node.destroy_node()
    _end_rclpy()


def _end_rclpy():
    """Shut rclpy down, where rclpy's own signal handler has not already done it."""
    try:
        rclpy.try_shutdown()
    except Exception:  # noqa: B902 -- RCLError 'rcl_shutdown already called': a SIGINT raced us
        if rclpy.ok():
            raise


if __name__ == '__main__':
    sys.exit(main())
