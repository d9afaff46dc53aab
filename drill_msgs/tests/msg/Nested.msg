# Nested types in the reference forms rosidl accepts, and every array kind.
# The parser also takes pkg/msg/Name and a bare Header (ROS 1 style), but
# rosidl_adapter and ros2msg readers such as mcap_ros2 do not, so they stay
# out of here; the parser's unit tests cover them.

std_msgs/Header header
AllPrimitives one
Arrays[] many
Point[2] corners
Point[<=3] path
Point[] cloud
drill_msgs/TorqueOnBit tob
std_msgs/Float64 value
Empty nothing
Empty[2] nothings
BoundedStrings strings
Keywords keywords
