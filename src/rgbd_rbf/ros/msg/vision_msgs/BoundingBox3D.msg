# A box in 3-D space: its centre pose and its size along the box axes.

# Position and orientation of the box centre.
geometry_msgs/Pose center

# Size of the box along its x, y, z axes, metres.
geometry_msgs/Vector3 size
