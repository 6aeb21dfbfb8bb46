# The ramps the leader's camera found in one image; header.stamp is the image's, frame_id the
# leader's map frame.
std_msgs/Header header
string image_frame              # the camera's optical frame
RampDetection[] detections
