from setuptools import find_packages, setup

package_name = "arm_bringup"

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
    description="Bringup, CLI, bags and test harness of the pilot-arm impedance pipeline.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "arm = arm_bringup.cli:main",
            "arm_recorder = arm_bringup.recorder:main",
            "arm_player = arm_bringup.player:main",
        ],
    },
)
