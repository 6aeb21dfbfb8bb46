# Boxes in one camera image; header.stamp and frame_id are those of the image.
std_msgs/Header header
ImageBox[] boxes
