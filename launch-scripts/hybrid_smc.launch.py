"""ROS 2 launch file for users with ROS 2 (Humble or newer):

    ros2 launch launch-scripts/hybrid_smc.launch.py
    ros2 launch launch-scripts/hybrid_smc.launch.py lockstep:=true namespace:=/arm1

Starts `hybrid-smc sim` and, 0.5 s later, `hybrid-smc controller` as plain executables
(they are not colcon packages) with the parameter files in config/. Build the custom
messages first to echo /hybrid_smc/state:  colcon build --base-paths msg && . install/setup.bash
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, TimerAction
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BIN = os.environ.get("HYBRID_SMC_BIN", os.path.join(ROOT, "target", "release", "hybrid-smc"))


def node(kind, params_file, extra):
    ns = LaunchConfiguration("namespace")
    return [BIN, kind, "--ros-args", "--params-file", os.path.join(ROOT, "config", params_file),
            "-r", ["__ns:=", ns]] + extra


def generate_launch_description():
    lockstep = LaunchConfiguration("lockstep")
    sim_rt = ExecuteProcess(cmd=node("sim", "sim.yaml", []), cwd=ROOT, output="screen",
                            condition=UnlessCondition(lockstep))
    sim_ls = ExecuteProcess(cmd=node("sim", "sim.yaml", ["-p", "mode:=lockstep"]), cwd=ROOT,
                            output="screen", condition=IfCondition(lockstep))
    ctl_rt = ExecuteProcess(cmd=node("controller", "controller.yaml", []), cwd=ROOT, output="screen",
                            condition=UnlessCondition(lockstep))
    ctl_ls = ExecuteProcess(cmd=node("controller", "controller.yaml", ["-p", "trigger:=measurement"]),
                            cwd=ROOT, output="screen", condition=IfCondition(lockstep))
    return LaunchDescription([
        DeclareLaunchArgument("lockstep", default_value="false",
                              description="simulator advances one control period per command"),
        DeclareLaunchArgument("namespace", default_value="/", description="namespace of both nodes"),
        sim_rt, sim_ls,
        TimerAction(period=0.5, actions=[ctl_rt, ctl_ls]),  # staggered start (RustDDS port race)
    ])
