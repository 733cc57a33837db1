"""ROS 2 infrastructure shared by every skintrace node: the sample executor, the
graph's QoS profiles, the node ``main()`` and parameter helpers, stamp conversion.

The lowest layer of the project: it imports rclpy and the ROS interface
packages, never another skintrace package (imports run bringup -> control ->
plant -> infra).
"""
