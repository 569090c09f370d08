# The feasibility node on a robot: the learning parameters at the paper's
# values (fig. 11) and the robot's outcome topics. Used by
# launch/feasibility.launch.py; copy it and change what your cell needs.
/**/feasibility_node:
  ros__parameters:
    alpha: 0.5
    p_min: 0.6
    p_max: 0.4
    tau: 0.8
    beta: 0.01
    theta: 0.5
    rebuild_every: 100
    bin_size: 10
    max_depth: 6
    # One topic per robot reporting outcomes; relative names follow the namespace.
    outcome_topics: [grasp_outcomes]
    feasibility_service: grasp_feasibility
    map_topic_prefix: selection_maps
