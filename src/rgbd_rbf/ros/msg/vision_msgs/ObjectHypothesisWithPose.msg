# A class hypothesis together with the object's pose under that hypothesis.

ObjectHypothesis hypothesis

# The object's pose, with its uncertainty.
geometry_msgs/PoseWithCovariance pose
