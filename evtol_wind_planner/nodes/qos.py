"""The QoS profiles of the ROS interface (README "Topics and services"), shared by the nodes."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# the latched outputs (paths, origin, markers, wind_field): a late joiner gets the last one
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST)
# The planner's own ends of mission_request and ~/plan_report keep more than the contract's depth 10 (QoS
# compatibility does not depend on depth): a burst of requests is neither dropped from the subscription's
# history before the executor takes it, nor are its reports overwritten in the writer's history before a
# reliable reader acknowledged them. Every request gets its report; none is lost inside DDS on this side.
REQUEST_BUFFER = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
# aircraft_state and battery_state: the latest sample is what counts (the node keeps only that one); best
# effort matches both best-effort and reliable publishers, and a slow executor skips to the newest
STATE_STREAM = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE,
                          history=HistoryPolicy.KEEP_LAST)
