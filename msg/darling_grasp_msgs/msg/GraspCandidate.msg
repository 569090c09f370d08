# One (orientation, approach) combination evaluated for an object, as returned by
# the grasp-feasibility service.

# Object orientation, one of "x_up", "y_up", "z_up".
string orientation

# Approach: the object axis the gripper travels along, one of "x", "y", "z".
string approach

# The four fields below are read from one body of evidence: `support` stored
# trials, of which some succeeded. Variant "paper": the trials in the region of
# the last built tree that the object falls in. Variant "improved": the 9
# stored trials nearest the object in the live store (after a detected change,
# only those since the change when at least 3 of the 9 are), so the answer
# reflects every outcome learned before the request.

# true when the grasp is predicted to succeed: p_lower > p_min gives true,
# p_upper < p_max gives false, and an interval between the two takes the
# majority of the trials. false when there is no evidence (support 0).
bool feasible

# Lower bound of the success probability given that evidence (Wilson score
# interval at confidence 1 - alpha), in [0, 1]. NaN when there is no evidence
# (support 0: no trials there yet, or no map built yet under variant "paper").
float64 p_lower

# Upper bound of that interval, in [0, 1]; NaN exactly when p_lower is NaN.
float64 p_upper

# Number of stored trials behind the interval; 0 means no evidence, unlike a
# confident failure.
uint32 support

# Whose trials the evidence above is: the fleet's (every source's, except
# those that departed from the fleet on this map) or the asking source's own
# (it departed from the fleet on this map).
uint8 EVIDENCE_FLEET = 0
uint8 EVIDENCE_SOURCE = 1

# One of the EVIDENCE_* codes above; EVIDENCE_FLEET whenever the request's
# source is empty.
uint8 evidence
