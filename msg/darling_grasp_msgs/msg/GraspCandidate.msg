# One (orientation, approach) combination evaluated for an object, as returned by
# the grasp-feasibility service.

# Object orientation, one of "x_up", "y_up", "z_up".
string orientation

# Approach: the object axis the gripper travels along, one of "x", "y", "z".
string approach

# true when the learned selection map predicts the grasp succeeds. Variant
# "paper": the region's label (p_lower > p_min; a region still indeterminate at
# the deepest split takes its majority). Variant "improved": most of the 9
# stored trials nearest the object succeeded.
bool feasible

# Lower bound of the success probability of the region the object falls in
# (Wilson score interval at confidence 1 - alpha), in [0, 1].
# NaN when the region holds no exemplars (no evidence) or no map is built yet.
float64 p_lower

# Upper bound of that interval, in [0, 1]; NaN exactly when p_lower is NaN.
float64 p_upper

# Number of stored exemplars in the region (the evidence behind the interval).
uint32 support
