# A list of 3-D detections, for a multi-object 3-D detector.

std_msgs/Header header

# One detection per detected object.
Detection3D[] detections
