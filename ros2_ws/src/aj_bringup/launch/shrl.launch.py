"""The graph of `aj run PRESET` under `ros2 launch`, for a full ROS 2 install.

    ros2 launch aj_bringup shrl.launch.py [preset:=shrl] [episodes:=10] [seed:=1]
        [max_steps:=2000] [out:=runs/launch] [record:=true] [mode:=lockstep]

The nodes, their names, namespace, parameter file and remaps come from the same code as `aj
run`'s supervisor (`aj_bringup.graph.prepare_graph`, which also writes `<out>/params.yaml`);
what the launch file does not have is `aj run`'s runner: no progress lines, no run folder CSVs
and no report (record a bag and run `aj report <out>/bag`). The env does not wait for a runner.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

#: Launch arguments and their defaults (the `aj run` flags of the same names).
ARGUMENTS = {'preset': 'shrl', 'episodes': '10', 'seed': '1', 'max_steps': '2000',
             'out': 'runs/launch', 'record': 'true', 'mode': 'lockstep'}


def nodes(context):
    """The Node actions of the run the launch arguments describe."""
    import os
    from aj_bringup.graph import prepare_graph
    from aj_bringup.presets import RunSpec
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    if value['record'] not in ('true', 'false'):
        raise ValueError(f"record: must be true or false, got {value['record']!r}")
    numbers = {}
    for name in ('episodes', 'seed', 'max_steps'):
        try:
            numbers[name] = int(value[name])
        except ValueError:
            raise ValueError(f'{name}: must be an integer, got {value[name]!r}') from None
    spec = RunSpec(preset=value['preset'], mode=value['mode'], **numbers).validate()
    out = value['out']
    bag_dir = os.path.join(out, 'bag') if value['record'] == 'true' else None
    specs = prepare_graph(spec, out, bag_dir, runner=False)
    return [Node(package=s.package, executable=s.executable, name=s.name,
                 namespace=s.namespace, parameters=[s.params_file, dict(s.params)],
                 remappings=list(s.remaps.items()), output='screen')
            for s in specs]


def generate_launch_description():
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default)
         for name, default in ARGUMENTS.items()] + [OpaqueFunction(function=nodes)])
