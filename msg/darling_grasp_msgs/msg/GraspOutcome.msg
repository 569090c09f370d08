# The outcome of one grasp trial, reported by a robot or a simulated gripper.
# The feasibility node learns one selection map per (orientation, approach) from these.

# When the trial ended (ROS time; sec + nanosec since the epoch).
builtin_interfaces/Time stamp

# Which robot or gripper made the trial, e.g. "gripper_sim" or "cell_3/left_hand".
# Non-empty. Together with trial_id it identifies the trial.
string source

# Trial number, unique per source; a repeated (source, trial_id) is rejected as a duplicate.
uint64 trial_id

# Object orientation in the gripper frame: which object axis points up.
# One of "x_up", "y_up", "z_up".
string orientation

# Approach: the object axis along which the gripper travels, one of "x", "y", "z".
string approach

# Object bounding-box extents in meters, in canonical superquadric order
# a_x <= a_y <= a_z. Exactly 3 finite values, each > 0 and at most 100 m.
float64[] object_extents

# true when the object was grasped and held, false when it slipped or was dropped.
bool success
