# How one robot's map is placed in the merged map (base_station, ~merge_status).
Header header
string robot
bool merged                  # placed in the merged map (or, for a known start: alignment accepted)
bool known_start             # the start pose came from <robot>/initial_pose
float64 acceptance_index     # agree / (agree + disagree) over cells known in both maps
int32 hypotheses             # alignment hypotheses evaluated
int32 level                  # merged level aligned against
string reason                # why not merged; empty when merged
