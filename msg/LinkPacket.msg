# One packet of a robot's store-and-forward link to the base station (mlm::link::Packet).
uint8 STANDALONE=0   # delivered once each (a pose)
uint8 SNAPSHOT=1     # the whole state of its stream (a full grid); supersedes older ones
uint8 DELTA=2        # applies on packet base_seq of its stream (a grid increment)
uint64 seq           # per robot, from 1, never reused
uint8 kind
uint64 base_seq      # DELTA only
string stream        # "grid/<level>", "pose"
float64 stamp        # when the robot made it [s]
uint8[] payload
