# The transforms of a tf tree broadcast at once (/tf, /tf_static).

geometry_msgs/TransformStamped[] transforms
