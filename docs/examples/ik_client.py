"""Call the dh_kinematics IK service from Python: a complete, runnable example.

Start the node first (``./dev run`` or ``dh_kinematics_node``), then:
    python docs/examples/ik_client.py 0.4 0.2 0.3
Asks for the UR5e tool pointing straight down at (x, y, z) in base_link and prints the joints.
"""

import sys

from dh_kinematics_interfaces.msg import KinematicsErrorCode
from dh_kinematics_interfaces.srv import SolveIK
import rclpy


def main(argv):
    x, y, z = (float(v) for v in argv[1:4]) if len(argv) >= 4 else (0.4, 0.2, 0.3)
    rclpy.init()
    node = rclpy.create_node('ik_client_example')
    client = node.create_client(SolveIK, '/dh_kinematics/solve_ik')
    if not client.wait_for_service(timeout_sec=10.0):
        print('service /dh_kinematics/solve_ik not available', file=sys.stderr)
        return 2
    req = SolveIK.Request()
    req.target.header.frame_id = 'base_link'      # any frame the node knows
    req.target.pose.position.x, req.target.pose.position.y = x, y
    req.target.pose.position.z = z
    # tool z axis pointing down: a rotation of pi about x, quaternion (x, y, z, w) = (1, 0, 0, 0)
    req.target.pose.orientation.x, req.target.pose.orientation.w = 1.0, 0.0
    req.timeout.nanosec = 100_000_000             # 0.1 s; zero means the node's default
    req.position_tolerance = 1e-6                 # metres
    req.orientation_tolerance = 1e-6              # radians
    # req.seed: leave empty to start from the latest joint state
    future = client.call_async(req)
    rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
    res = future.result()
    node.destroy_node()
    rclpy.try_shutdown()
    if res is None:
        print('no response', file=sys.stderr)
        return 2
    if res.error_code.val != KinematicsErrorCode.SUCCESS:
        print(f'IK failed ({res.error_code.val}): {res.message}', file=sys.stderr)
        return 1
    for name, q in zip(res.solution.name, res.solution.position):
        print(f'{name} = {q:+.6f} rad')
    print(f'residual: {res.position_error:.2e} m, {res.orientation_error:.2e} rad')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv))
