# Result code of a dh_kinematics service call (modelled on moveit_msgs/MoveItErrorCodes:
# the codes that exist there keep MoveIt's values).
int32 val

int32 SUCCESS=1
int32 FAILURE=99999
# The solver ran out of its time budget (the request's timeout) before meeting the tolerances.
int32 TIMED_OUT=-6
# The request is malformed: non-unit or non-finite quaternion, NaN, tolerance < 0, ...
int32 INVALID_REQUEST=-10
# The seed / robot_state is unusable: unknown joint names, wrong length, non-finite values.
int32 INVALID_ROBOT_STATE=-17
# ik_link_name / fk_link_names names a frame that the robot does not have.
int32 INVALID_LINK_NAME=-18
# header.frame_id of the target names a frame that the node does not know.
int32 FRAME_TRANSFORM_FAILURE=-21
# The target is out of reach: no joint vector meets the tolerances.
int32 NO_IK_SOLUTION=-31
# Solutions meet the tolerances, but none lies within the joint limits.
int32 JOINT_LIMITS_VIOLATED=-32
