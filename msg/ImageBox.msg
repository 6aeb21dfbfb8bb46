# An axis-aligned box in an image [pixels, inclusive], e.g. a ramp seen by a camera.
int32 ramp                      # index of the ramp in the world (ground truth) or -1
int32 x_min
int32 y_min
int32 x_max
int32 y_max
int32 visible_pixels            # pixels of the object inside the box
