# One 3-D detection: class hypotheses with their poses, and the box around the object.

std_msgs/Header header

# Class hypotheses; classes not listed have score 0.
ObjectHypothesisWithPose[] results

# The box around the object.
BoundingBox3D bbox

# Identifies the same object across detection messages (may be empty).
string id
