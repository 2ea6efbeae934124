"""Launch the gearbox_monitor condition-monitoring node.

  ros2 launch gearbox_monitor gearbox_monitor.launch.py \
      [config:=/path/plant.yaml] [namespace:=/plant] [node_name:=gearbox_monitor] \
      [params_file:=/path/params.yaml] [use_sim_time:=true] [managed:=true] [log_level:=debug]

The package is laid out by `gearbox_monitor install --prefix DIR` (then
`export AMENT_PREFIX_PATH=DIR:$AMENT_PREFIX_PATH`). launch_ros runs
`lib/gearbox_monitor/gearbox_monitor_node [--config F] [--managed] --ros-args --log-level L
--ros-args -r __node:=NAME -r __ns:=NS --params-file <use_sim_time> [--params-file P]`;
the node_name and namespace given here override the `node:` section of the configuration.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'gearbox_monitor'

ARGUMENTS = [
    ('config', '',
     'configuration file (YAML; empty: the built-in system of the paper)'),
    ('namespace', '', 'namespace of the node (empty: the root namespace)'),
    ('node_name', 'gearbox_monitor', 'name of the node'),
    ('params_file', '',
     'a ros__parameters file, e.g. the params.yaml of `gearbox_monitor calibrate` (empty: none)'),
    ('use_sim_time', 'false', 'take the time from /clock (true|false)'),
    ('managed', 'false',
     'a managed (lifecycle) node that waits for configure/activate (true|false)'),
    ('log_level', 'info', 'the least severity logged (debug|info|warn|error|fatal)'),
]


def _flag(context, name):
    """A true|false launch argument as a bool; anything else is an error naming it."""
    text = LaunchConfiguration(name).perform(context).strip().lower()
    if text in ('true', '1', 'yes', 'on'):
        return True
    if text in ('false', '0', 'no', 'off', ''):
        return False
    raise ValueError(f"launch argument {name}:={text!r}: expected true or false")


def _node(context):
    config = os.path.expanduser(LaunchConfiguration('config').perform(context).strip())
    params_file = os.path.expanduser(LaunchConfiguration('params_file').perform(context).strip())
    arguments = []
    if config:
        arguments += ['--config', config]
    if _flag(context, 'managed'):
        arguments += ['--managed']
    parameters = [{'use_sim_time': _flag(context, 'use_sim_time')}]
    if params_file:
        # launch_ros would skip a missing parameter file with a warning; the node would then
        # serve without the parameters asked for.
        if not os.path.isfile(params_file):
            raise FileNotFoundError(f'launch argument params_file:={params_file}: no such file')
        parameters.append(params_file)
    return [
        Node(
            package=PACKAGE,
            executable='gearbox_monitor_node',
            name=LaunchConfiguration('node_name'),
            namespace=LaunchConfiguration('namespace'),
            parameters=parameters,
            arguments=arguments,
            ros_arguments=['--log-level', LaunchConfiguration('log_level')],
            output='screen',
        )
    ]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(name, default_value=default, description=description)
            for name, default, description in ARGUMENTS
        ]
        + [OpaqueFunction(function=_node)]
    )
