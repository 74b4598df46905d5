from setuptools import find_packages, setup

package_name = "arm_ik"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["cockpits/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="Pilot arm impedance maintainers",
    maintainer_email="maintainers@pilot-arm-impedance.invalid",
    description="Redundant inverse kinematics of the pilot's arm (thesis chapter 3).",
    license="Apache-2.0",
    entry_points={"console_scripts": ["ik_node = arm_ik.node:main"]},
)
