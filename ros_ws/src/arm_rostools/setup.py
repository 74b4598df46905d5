from setuptools import find_packages, setup

package_name = "arm_rostools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Pilot arm impedance maintainers",
    maintainer_email="maintainers@pilot-arm-impedance.invalid",
    description="Generic ROS 2 tooling the Jazzy wheels lack: rosbag2-compatible MCAP bags, "
                "player, recorder, graph launcher and test harness, topic and node inspection.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["arm_recorder = arm_rostools.cli.record:main",
                                      "arm_player = arm_rostools.play.node:main"]},
)
