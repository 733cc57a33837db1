"""ROS 2 infrastructure shared by every skintrace node, one job per module:
``executor`` (the sample executor), ``qos`` (the graph's QoS profiles),
``node_main`` (``run_node``: the node ``main()``, exit, stack dump, real-time
priority), ``params`` (the parameter schema and its runtime: declare, validator,
docs tables, loop-wide agreement), ``stamps`` (stamp conversion).

The lowest layer of the project: it imports rclpy and the ROS interface
packages, never another skintrace package (imports run bringup -> control ->
plant -> infra).
"""
