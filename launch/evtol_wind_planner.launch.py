"""Launch the three nodes with config/planner_node.yaml (full ROS 2 installs: needs launch and launch_ros).

    ros2 launch evtol_wind_planner evtol_wind_planner.launch.py [params_file:=...] [field:=dfw]

Kept in step with setup.py's console scripts: planner_node, great_circle_node, wind_field_node.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    default_params = os.path.join(get_package_share_directory("evtol_wind_planner"), "config", "planner_node.yaml")
    params = LaunchConfiguration("params_file")
    field = LaunchConfiguration("field")
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="parameters of the three nodes"),
        DeclareLaunchArgument("field", default_value="ny", description="wind field: dfw | ny | dfw-simulated | "
                                                                       "calm | uniform"),
        Node(package="evtol_wind_planner", executable="wind_field_node", name="wind_field_source",
             parameters=[params, {"field": field}], output="screen"),
        Node(package="evtol_wind_planner", executable="planner_node", name="wind_optimal_planner",
             parameters=[params], output="screen"),
        Node(package="evtol_wind_planner", executable="great_circle_node", name="great_circle_planner",
             parameters=[params], output="screen"),
    ])
