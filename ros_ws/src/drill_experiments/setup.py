from setuptools import find_packages, setup

package_name = "drill_experiments"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # The graph's topic table (live/topics.yaml links to drill_ros/topics.yaml in the repo; an
    # installed package gets a copy), also under share/ where ROS tools look for package files.
    package_data={"drill_experiments.live": ["topics.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml", "drill_experiments/live/topics.yaml"]),
    ],
    # What pip can install. The ROS 2 half (rclpy, rcl_interfaces, std_msgs, sensor_msgs and
    # drill_msgs, for drill_experiments.live and what runs through it) comes from a ROS install
    # or the ros-jazzy-* wheels, not under these names: package.xml declares it.
    install_requires=["setuptools", "numpy", "scipy", "matplotlib", "pyyaml", "ruamel.yaml",
                      "rosbags", "mcap", "tqdm"],
    python_requires=">=3.10",
    zip_safe=False,
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "plot_run = drill_experiments.batch.plot_run:main",
        "run_scenario = drill_experiments.programme.run_scenario:main",
        "speed_sweep = drill_experiments.programme.speed_sweep:main",
        "well_run = drill_experiments.programme.well_run:main",
        "analyze = drill_experiments.analysis.analyze:main",
        "drill_launch = drill_experiments.live.launch:main",
        "drill_topic = drill_experiments.cli.topic:main",
        "drill_param = drill_experiments.cli.param:main",
        "drill_service = drill_experiments.cli.service:main",
    ]},
)
