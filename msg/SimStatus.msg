# Progress of the simulator, latched; done is true once every robot finished its route.
std_msgs/Header header          # stamp: current sim time
string world                    # world name
uint32 seed                     # seed of every noise draw
float64 route_done_fraction     # share of the routes driven, over all robots [0, 1]
bool done
