# Parameters of the jammed-finger demo (the paper's experiment of section 3.1),
# in the standard ROS 2 layout. The keys match the nodes in any namespace
# (/**/name), so the demo runs unchanged under namespace:=/cell_1.
# Used by launch/demo.launch.py and launch_scripts/demo.sh.
/**/feasibility_node:
  ros__parameters:
    # Learning and forgetting: the paper's values (fig. 11).
    alpha: 0.5
    p_min: 0.6
    p_max: 0.4
    tau: 0.8
    beta: 0.01
    theta: 0.5
    rebuild_every: 100
    bin_size: 10
    max_depth: 6
    # Relative names: they follow the namespace.
    outcome_topics: [grasp_outcomes]
    feasibility_service: grasp_feasibility

/**/gripper_sim:
  ros__parameters:
    feasibility_service: grasp_feasibility
    outcome_topic: grasp_outcomes
    # z-up objects approached along z, as in the paper's fig. 9 to 12.
    combinations: [z_up/z]
    rate_hz: 200.0
    max_trials: 4000
    jam_after_trials: 2000
    eval_every: 100
    eval_objects: 300
    p_flip: 0.0
    seed: 1
