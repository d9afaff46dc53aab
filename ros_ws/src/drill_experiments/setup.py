from setuptools import find_packages, setup

package_name = "drill_experiments"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy", "scipy", "matplotlib", "pyyaml", "rosbags", "tqdm"],
    zip_safe=True,
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "plot_run = drill_experiments.plot_run:main",
        "run_scenario = drill_experiments.run_scenario:main",
        "speed_sweep = drill_experiments.speed_sweep:main",
        "analyze = drill_experiments.analyze:main",
    ]},
)
